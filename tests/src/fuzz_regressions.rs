//! Regression tests from fuzzing: every minimised crash the fuzz targets in `fuzz/` found, kept as an input that must now give a clear error.
