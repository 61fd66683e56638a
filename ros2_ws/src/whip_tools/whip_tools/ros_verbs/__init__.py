"""The `whip ros` verbs, one module each (as ros2cli's): add_arguments(parser), main(args)."""
