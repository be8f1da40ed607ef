"""An independent NumPy implementation of the model, for tests and benchmarks (imports no
other part of jaxpallet)."""
