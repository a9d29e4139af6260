"""One parameter table per node: it declares the ROS parameters (with descriptor, unit and
range), validates choices, prints the node's --help and writes its example params file.

    TABLE = ParameterTable(
        Parameter('lining', 'new', "lining: 'new' | 'worn' | CSV table path"),
        Parameter('publish_rate_hz', 1000.0, 'periods per second [Hz]', low=1.0, high=1e5),
        Parameter('time_mode', 'realtime', 'time base', choices=('realtime', 'lockstep')),
    )
    values = TABLE.declare(node)            # {name: value}; StartupError on a bad choice

The unit of a parameter is in its name (``_s``, ``_N``, ``_hz``...) and in its description.
A parameter's type is its default's. ROS users type integers: an integer given for a float
parameter (``-p duration_s:=1``, ``duration_s: 1`` in a --params-file, ``ros2 param set ...
duration_s 1``) is taken as that double, before ROS checks the type and the range, so the
parameter stays statically a double (what the node reads and ``ros2 param get`` shows).

Importing this module (and a node's table, e.g. clutch_dynamics.node_parameters) does not
import rclpy: the scenario loader, sweep workers and the offline simulation read the
tables; the ROS types are imported where a node declares or sets its parameters.
"""
from dataclasses import dataclass
from typing import Optional

import yaml

from clutch_common.time_base import Period


class StartupError(Exception):
    """Parameters (or files they name) a node cannot start with; str() is one line."""


def period_parameter(values, name):
    """The time_base.Period of the period parameter `name` [s] of values (declare()'s
    dict); StartupError naming it unless it is a whole number of nanoseconds."""
    try:
        return Period.from_seconds(values[name])
    except ValueError as error:
        raise StartupError(f'{name}: {error}') from None


@dataclass(frozen=True)
class Parameter:
    name: str
    default: object                  # bool, int, float, str (its type is the parameter's)
    description: str                 # what it does, with the unit
    low: Optional[float] = None      # range (both or neither)
    high: Optional[float] = None
    read_only: bool = True
    choices: Optional[tuple] = None  # allowed values of a string parameter
    default_text: Optional[str] = None   # --help's default when it is computed (e.g. from a file)

    def descriptor(self):
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
        descriptor = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.low is not None:
            if isinstance(self.default, int) and not isinstance(self.default, bool):
                descriptor.integer_range = [IntegerRange(
                    from_value=int(self.low), to_value=int(self.high), step=1)]
            else:
                descriptor.floating_point_range = [FloatingPointRange(
                    from_value=float(self.low), to_value=float(self.high), step=0.0)]
        if self.choices:
            descriptor.additional_constraints = f"one of: {', '.join(self.choices)}"
        return descriptor

    def as_declared(self, given):
        """given (an rclpy Parameter of this name) with an integer for a float parameter
        made that double; anything else as it is, for ROS to check."""
        from rclpy.parameter import Parameter as RosParameter
        if isinstance(self.default, float) and given.type_ == RosParameter.Type.INTEGER:
            return RosParameter(given.name, RosParameter.Type.DOUBLE, float(given.value))
        return given

    def problem(self, value):
        """Why value is not allowed ('' when it is): the choices; ROS checks the ranges."""
        if self.choices and value not in self.choices:
            return f"parameter {self.name} is {value!r}; expected one of: {', '.join(self.choices)}"
        return ''


class ParameterTable:
    """The parameters of one node, in the order of its --help and example file."""

    def __init__(self, *parameters):
        self.parameters = {p.name: p for p in parameters}

    def __iter__(self):
        return iter(self.parameters.values())

    def __getitem__(self, name):
        return self.parameters[name]

    def declare(self, node, defaults=None, names=None):
        """Declare the parameters (all, or those of names) on node; defaults overrides some
        defaults (e.g. ones read from a file). Returns {name: value} of every parameter
        declared so far. Raises StartupError for a value outside its choices; ROS raises
        ParameterException for a wrong type or a value out of range. The node registers
        pre_set_parameters_callback and set_parameters_callback once (SuiteNode does)."""
        defaults = defaults or {}
        # the values given at start (-p, --params-file) are the node's overrides, which
        # declare_parameter type-checks; rclpy (Jazzy) has no public accessor of them
        overrides = node._parameter_overrides
        for parameter in self:
            if names is not None and parameter.name not in names:
                continue
            if parameter.name in overrides:
                overrides[parameter.name] = parameter.as_declared(overrides[parameter.name])
            node.declare_parameter(parameter.name, defaults.get(parameter.name, parameter.default),
                                   parameter.descriptor())
            problem = parameter.problem(node.get_parameter(parameter.name).value)
            if problem:
                raise StartupError(problem)
        return {name: node.get_parameter(name).value for name in self.parameters
                if node.has_parameter(name)}

    def pre_set_parameters_callback(self, parameters):
        """Run-time sets with integers for float parameters made those doubles, before ROS
        checks types and ranges (rclpy joins the lists of all pre-set callbacks of a node:
        register only this one)."""
        return [self.parameters[p.name].as_declared(p) if p.name in self.parameters else p
                for p in parameters]

    def set_parameters_callback(self, parameters):
        """Reject run-time changes outside the choices (ROS checks read_only and ranges)."""
        from rcl_interfaces.msg import SetParametersResult
        for parameter in parameters:
            if parameter.name in self.parameters:
                problem = self.parameters[parameter.name].problem(parameter.value)
                if problem:
                    return SetParametersResult(successful=False, reason=problem)
        return SetParametersResult(successful=True)

    def help_text(self):
        """The parameter list of --help."""
        lines = []
        for p in self:
            limits = ''
            if p.low is not None:
                limits = f', {p.low:g}..{p.high:g}'
            if p.choices:
                limits = f", {' | '.join(p.choices)}"
            changeable = '' if p.read_only else ', settable at run time'
            default = p.default_text or repr(p.default)
            lines.append(f'  {p.name} (default {default}{limits}{changeable})\n'
                         f'      {p.description}')
        return '\n'.join(lines)

    def markdown(self):
        """The parameter reference of the docs: a Markdown table of every parameter."""
        rows = ['| parameter | default | range | at run time | meaning |', '|---|---|---|---|---|']
        for p in self:
            limits = (f'{p.low:g} .. {p.high:g}' if p.low is not None
                      else ' \\| '.join(f'`{c}`' for c in p.choices) if p.choices else '')
            default = p.default_text or f'`{p.default!r}`'
            text = p.description.replace('|', '\\|')
            rows.append(f"| `{p.name}` | {default} | {limits} | {'' if p.read_only else 'settable'} "
                        f'| {text} |')
        return '\n'.join(rows) + '\n'

    def example_yaml(self, node_name, header, defaults=None):
        """An example --params-file for node_name with every parameter at its default, the
        description as a comment."""
        defaults = defaults or {}
        lines = [f'# {line}'.rstrip() for line in header.splitlines()]
        lines += [f'{node_name}:', '  ros__parameters:']
        for p in self:
            value = yaml.safe_dump(defaults.get(p.name, p.default), default_flow_style=True)
            value = value.strip().removesuffix('...').strip()
            # a computed default (e.g. from a file) is shown commented out, so that the
            # example file does not override its source
            comment = '# ' if p.default_text else ''
            note = f'; default {p.default_text}' if p.default_text else ''
            lines.append(f'    {comment}{p.name}: {value}    # {p.description}{note}')
        return '\n'.join(lines) + '\n'
