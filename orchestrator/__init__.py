"""The co-simulation master, scenarios, results, statistics, plots and the command line."""
