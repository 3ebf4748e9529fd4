"""Pictures: overlays, plots, video, live viewer."""
