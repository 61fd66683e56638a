"""
Interface types by name, messages from YAML and back, for the `whip ros` verbs.

`interface('whip_msgs/srv/Optimise')` imports the class; `fill(message, data)` sets the
fields of a dict (from YAML, ros2cli's syntax: "{target: 3, max_evaluations: 39}"),
naming an unknown field or a value of the wrong kind; `as_data(message)` gives the dict
back, for printing as YAML.
"""
import array
import importlib

import yaml

KINDS = ('msg', 'srv', 'action')


class MessageError(ValueError):
    """A type that does not exist, or YAML that does not fit it."""


def interface(name: str, kind: str = None):
    """Return the class of 'pkg/msg/Type' (or 'pkg/Type' with `kind`); MessageError if none."""
    parts = name.strip('/').split('/')
    if len(parts) == 2 and kind:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or parts[1] not in KINDS or (kind and parts[1] != kind):
        expected = f'pkg/{kind or "msg"}/Type'
        raise MessageError(f'{name!r} is not an interface type name ({expected})')
    package, group, type_name = parts
    try:
        return getattr(importlib.import_module(f'{package}.{group}'), type_name)
    except (ImportError, AttributeError):
        raise MessageError(f'unknown type {name!r} (is its package built and sourced?)') from None


def typed_request(type_name: str, kind: str, text: str):
    """
    Return (the interface class, its request or goal filled from YAML `text`).

    `kind` is 'srv' (a Request) or 'action' (a Goal); MessageError naming what is wrong.
    """
    interface_class = interface(type_name, kind)
    empty = interface_class.Request() if kind == 'srv' else interface_class.Goal()
    return interface_class, fill(empty, parse(text))


def parse(text: str) -> dict:
    """Return the dict of a YAML mapping ('' is {}); MessageError naming what is wrong."""
    if not text or not text.strip():
        return {}
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise MessageError(f'not YAML: {" ".join(str(error).split())}') from None
    if not isinstance(data, dict):
        raise MessageError(f'expected a YAML mapping like "{{field: value}}", got {text!r}')
    return data


def fill(message, data: dict, where: str = ''):
    """Set `message`'s fields from `data` (nested dicts for nested messages); return it."""
    fields = message.get_fields_and_field_types()
    for key, value in data.items():
        if key not in fields:
            known = ', '.join(fields) or 'none'
            raise MessageError(f'{type(message).__name__} has no field {where}{key!r} '
                               f'(its fields: {known})')
        current = getattr(message, key)
        try:
            if hasattr(current, 'get_fields_and_field_types'):
                if not isinstance(value, dict):
                    raise TypeError(f'a mapping for the message {fields[key]}')
                fill(current, value, f'{where}{key}.')
            elif isinstance(current, list) and current and \
                    hasattr(current[0], 'get_fields_and_field_types'):
                raise TypeError('lists of messages are not supported here')
            else:
                setattr(message, key, _coerced(fields[key], value))
        except (TypeError, ValueError, AssertionError) as error:
            raise MessageError(f'field {where}{key} ({fields[key]}): '
                               f'{" ".join(str(error).split()) or "a value of another type"}'
                               ) from None
    return message


def _coerced(kind: str, value):
    """Return YAML's value as the field wants it: an integer where a float is asked is one."""
    if kind.split('<')[-1].split('[')[0].rstrip('>') in ('double', 'float'):
        if isinstance(value, list):
            return [float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                    for v in value]
        if isinstance(value, int) and not isinstance(value, bool):
            return float(value)
    return value


def as_data(message):
    """Return a message as plain data (dicts, lists, numbers, strings)."""
    if hasattr(message, 'get_fields_and_field_types'):
        return {name: as_data(getattr(message, name))
                for name in message.get_fields_and_field_types()}
    if isinstance(message, (list, tuple, array.array)) or type(message).__name__ == 'ndarray':
        return [as_data(v) for v in message]
    if isinstance(message, bytes):
        return list(message)
    return message


def to_yaml(message) -> str:
    """Return a message as YAML, as `ros2 topic echo` prints it."""
    return yaml.safe_dump(as_data(message), sort_keys=False, default_flow_style=False).rstrip()


def field(message, path: str):
    """Return the value at a dotted field path ('header.stamp.sec'); MessageError if none."""
    value = message
    for name in path.split('.'):
        if not hasattr(value, 'get_fields_and_field_types') or \
                name not in value.get_fields_and_field_types():
            raise MessageError(f'no field {path!r} in {type(message).__name__}')
        value = getattr(value, name)
    return value
