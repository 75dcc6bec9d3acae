"""A node's parameters from the one description of the options (ros/options.py): each declared read-only with
its type, range, accepted values and description, its value checked as the Option checks it."""

from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node

from ..core.errors import GaasError
from .compat.lifecycle import given_parameter
from .options import BY_NAME, Option, OptionError

KINDS = {str: ParameterType.PARAMETER_STRING, float: ParameterType.PARAMETER_DOUBLE,
         int: ParameterType.PARAMETER_INTEGER, bool: ParameterType.PARAMETER_BOOL}


def descriptor(o: Option) -> ParameterDescriptor:
    """The read-only ParameterDescriptor of `o`: its type, range, accepted values and description. Typed
    dynamically where users write another type: a double as an integer (`-p duration:=2`), a string option
    that takes numbers as a double (`governor_fraction:=0.5`) and YAML words as a bool (`governor:=off`);
    Option.check takes the value."""
    desc = ParameterDescriptor(name=o.name, type=KINDS[o.kind], description=o.description, read_only=True,
                               additional_constraints=o.allowed(), dynamic_typing=o.kind is float or
                               (o.kind is str and bool(o.choices)))
    if o.bounds and o.kind is float:
        desc.floating_point_range = [FloatingPointRange(from_value=o.bounds[0], to_value=o.bounds[1])]
    elif o.bounds and o.kind is int:
        desc.integer_range = [IntegerRange(from_value=int(o.bounds[0]), to_value=int(o.bounds[1]), step=1)]
    return desc


def declare(node: Node, name: str) -> object:
    """Declare parameter `name` of ros/options.py (read-only, its range and description) and
    return its value as the Option checks it; a GaasError names the parameter."""
    o = BY_NAME[name]
    try:
        try:
            return o.check(node.declare_parameter(name, o.node_default, descriptor(o)).value)
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            # the descriptor refused the value given (-p): say why as Option.check says it (one wording)
            given = given_parameter(node, name)
            o.check(given if given is not None else o.node_default)
            raise GaasError(f"parameter {name}: {exc.args[0] if exc.args else exc}") from None
    except OptionError as exc:
        raise GaasError(f"parameter {name}: {exc}") from None
