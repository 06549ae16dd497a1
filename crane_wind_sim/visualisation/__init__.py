"""What a run looks like: plots of a bag, the animation, and the live Foxglove view."""
