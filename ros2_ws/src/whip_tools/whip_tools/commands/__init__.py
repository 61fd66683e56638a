"""The `whip` commands, one module each: its docstring, HELP, add_arguments(parser), main(args)."""
