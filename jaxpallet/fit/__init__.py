"""Fitting the model to data: least squares, calibration, friction identification, validation."""
