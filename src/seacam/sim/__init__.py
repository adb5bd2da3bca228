"""Scene simulator: what a given camera would see of a given scene, with exact ground truth."""
