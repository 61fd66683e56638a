"""Declaring node parameters: one helper, every parameter with a description."""
from rcl_interfaces.msg import ParameterDescriptor


def declare(node, name: str, default, description: str, read_only: bool = False):
    """Declare `name` on `node` with its default and description; return its value."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    return node.declare_parameter(name, default, descriptor).value
