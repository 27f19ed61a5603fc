"""FMI 2.0 co-simulation units (pythonfmu slaves) and the step that builds the .fmu files."""
