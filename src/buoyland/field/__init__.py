"""Field tools: the toolkit's algorithms on real logs, video, cameras and autopilot links."""
