"""Controller design around the core: the linear model, the Gymnasium environments and the FMU."""
