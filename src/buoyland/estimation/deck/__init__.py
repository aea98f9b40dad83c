"""The deck's motion estimated and predicted: heave filters, their batch, spectral and AR models."""
