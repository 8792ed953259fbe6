"""The games of the benchmark, one module each."""
