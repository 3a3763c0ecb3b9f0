"""The `hpfvva` command line (installed as hpfvva.cli): parse arguments, call the package, map errors to exit status."""
