"""Pictures of results: videos of episodes and plots of flights, runs and studies."""
