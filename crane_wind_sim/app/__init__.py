"""The application: the crane-wind-sim command (one module per subcommand) and the demo."""
