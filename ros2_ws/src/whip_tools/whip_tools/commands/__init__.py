"""The `whip` commands, one module each: HELP, DESCRIPTION, add_arguments(parser), main(args)."""
