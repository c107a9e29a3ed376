"""Proto messages to and from the client's dataclasses, by field name, from the descriptors.

A dataclass field is named after its proto field (a trailing underscore allowed, for `lambda`);
its type hint says how the value converts: a dataclass for a message, Optional for a field that
may be absent (None when the message does not have it), List for a repeated field.
"""

import dataclasses
import enum
import functools
import typing
from typing import Any, Dict, Tuple, Type, TypeVar

from google.protobuf.descriptor import EnumDescriptor, FieldDescriptor
from google.protobuf.message import Message

T = TypeVar("T")


def proto_name(field_name: str) -> str:
    """The proto field for a dataclass field: `lambda_` is `lambda`."""
    return field_name.rstrip("_")


def _unwrap_optional(hint: Any) -> Any:
    if typing.get_origin(hint) is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return hint


def _is_optional(hint: Any) -> bool:
    return typing.get_origin(hint) is typing.Union and type(None) in typing.get_args(hint)


# How a field converts, decided once a class (get_type_hints and friends are slow; a summary
# of 100,000 channels converts 1.4 million fields).
_LIST_OF_DATACLASSES, _LIST_OF_ENUMS, _LIST, _ABSENT_IS_NONE, _DATACLASS, _ENUM, _VALUE = range(7)


@functools.lru_cache(maxsize=None)
def _plan(cls: type, descriptor) -> Tuple[Tuple[str, str, int, Any, Any], ...]:
    """Per dataclass field: its name, the proto field's, how it converts, the element or
    nested dataclass (or the enum type), and for an optional field, how it converts when set."""
    hints = typing.get_type_hints(cls)
    plan = []
    for field in dataclasses.fields(cls):
        fd = descriptor.fields_by_name.get(proto_name(field.name))
        if not field.init or fd is None:
            continue
        hint = hints[field.name]
        inner = _unwrap_optional(hint)
        if fd.label == FieldDescriptor.LABEL_REPEATED:
            (element,) = typing.get_args(inner) or (Any,)
            if dataclasses.is_dataclass(element):
                plan.append((field.name, fd.name, _LIST_OF_DATACLASSES, element, None))
            elif fd.enum_type is not None:
                plan.append((field.name, fd.name, _LIST_OF_ENUMS, fd.enum_type, None))
            else:
                plan.append((field.name, fd.name, _LIST, None, None))
            continue
        if dataclasses.is_dataclass(inner):
            how, arg = _DATACLASS, inner
        elif fd.enum_type is not None:
            how, arg = _ENUM, fd.enum_type
        else:
            how, arg = _VALUE, None
        if _is_optional(hint) and fd.has_presence:
            plan.append((field.name, fd.name, _ABSENT_IS_NONE, arg, how))
        else:
            plan.append((field.name, fd.name, how, arg, None))
    return tuple(plan)


def _value(how: int, arg: Any, value: Any) -> Any:
    if how == _VALUE:
        return value
    if how == _DATACLASS:
        return from_message(arg, value)
    if how == _ENUM:
        return arg.values_by_number[value].name
    if how == _LIST_OF_DATACLASSES:
        return [from_message(arg, m) for m in value]
    if how == _LIST_OF_ENUMS:
        return [arg.values_by_number[v].name for v in value]
    return list(value)


def from_message(cls: Type[T], message: Message) -> T:
    """A `cls` dataclass with the values of `message` (enums as their names)."""
    values: Dict[str, Any] = {}
    for name, field, how, arg, when_set in _plan(cls, message.DESCRIPTOR):
        if how == _ABSENT_IS_NONE:
            values[name] = (_value(when_set, arg, getattr(message, field))
                            if message.HasField(field) else None)
        else:
            values[name] = _value(how, arg, getattr(message, field))
    return cls(**values)


def enum_value(enum_type: EnumDescriptor, value: Any, what: str) -> int:
    """The number of an enum value given as its number, its full name ("WINDOW_TYPE_TRAILING")
    or its short name in any case ("trailing")."""
    if isinstance(value, enum.Enum):
        value = value.value
    if isinstance(value, int) and not isinstance(value, bool):
        if value not in enum_type.values_by_number:
            raise ValueError("%s = %d: not a %s value" % (what, value, enum_type.name))
        return value
    if isinstance(value, str):
        wanted = value.upper().replace("-", "_")
        for v in enum_type.values:
            if v.name == wanted or v.name.endswith("_" + wanted):
                return v.number
    choices = ", ".join(v.name for v in enum_type.values)
    raise ValueError("%s = %r: one of %s (or the part after the prefix, in any case)"
                     % (what, value, choices))


def to_message(obj: Any, message: Message, what: str) -> None:
    """Sets on `message` every field of the dataclass `obj` that is not None.

    Nested values may be dataclasses or proto messages; enums take what enum_value does.
    Two members of one oneof both set are an error (the proto would keep only the last).
    """
    descriptor = message.DESCRIPTOR
    oneofs: Dict[str, str] = {}
    for field in dataclasses.fields(obj):
        value = getattr(obj, field.name)
        if value is None:
            continue
        name = proto_name(field.name)
        fd = descriptor.fields_by_name.get(name)
        if fd is None:
            raise ValueError("%s.%s: %s has no such field" % (what, name, descriptor.full_name))
        if fd.containing_oneof is not None and not fd.containing_oneof.name.startswith("_"):
            group = fd.containing_oneof.name
            if group in oneofs:
                raise ValueError("%s: %s and %s are alternatives (oneof %s); set one"
                                 % (what, oneofs[group], name, group))
            oneofs[group] = name
        path = "%s.%s" % (what, name)
        if fd.message_type is not None:
            target = getattr(message, name)
            if isinstance(value, Message):
                target.CopyFrom(value)
            elif dataclasses.is_dataclass(value):
                to_message(value, target, path)
                target.SetInParent()
            else:
                raise TypeError("%s: expected %s or its message, got %r"
                                % (path, fd.message_type.name, value))
        elif fd.enum_type is not None:
            setattr(message, name, enum_value(fd.enum_type, value, path))
        else:
            setattr(message, name, value)
