"""The `bcfe` command line (installed as ``bcfe_cli``): parsing, progress, printing only."""
