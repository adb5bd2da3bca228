"""Camera roll, pitch and yaw from the skyline and a Digital Surface Model (thesis ch. 3)."""
