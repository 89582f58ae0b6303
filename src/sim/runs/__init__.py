"""One run closed on a model: the LIPM, Talos walking, Talos standing; and its results."""
