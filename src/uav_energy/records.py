"""Frozen dataclasses that are cheap to make: the monitor makes one per sample and a handful
per prediction, and a frozen dataclass's generated ``__init__`` sets each field with
``object.__setattr__`` (the class's own ``__setattr__`` refuses), which makes a record of
seven fields ~0.9 us here against ~0.45 us for one that fills its instance dict at once.

:func:`fast_init` gives a frozen dataclass such an ``__init__``: the same parameters,
defaults and resulting instance (fields, equality, hash, repr, pickling,
``dataclasses.replace``), and the instance stays frozen (assigning a field raises
FrozenInstanceError as before). Only plain dataclasses are taken: frozen, not slotted, no
``__post_init__``, no init=False or keyword-only fields, no ``InitVar``, and no field named
``self`` or starting with ``__fi_`` (the generated code's own names).
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

T = TypeVar("T")

_FACTORY = object()  # stands for a default_factory default in the generated signature


def fast_init(cls: type[T]) -> type[T]:
    """``cls`` (a frozen dataclass) with an ``__init__`` that sets its instance dict in one
    assignment. The generated one is kept as ``__init__.dataclass_init`` (for tests)."""
    params = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen:
        raise TypeError(f"fast_init: {cls.__name__} is not a frozen dataclass")
    if "__slots__" in cls.__dict__ or hasattr(cls, "__post_init__"):
        raise TypeError(f"fast_init: {cls.__name__} has __slots__ or __post_init__")
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    every = cls.__dataclass_fields__  # type: ignore[attr-defined]
    if len(every) != len(fields) or any(not f.init or f.kw_only for f in fields):
        raise TypeError(f"fast_init: {cls.__name__} has InitVar, init=False or kw_only fields")
    clash = [f.name for f in fields if f.name == "self" or f.name.startswith("__fi_")]
    if clash:
        raise TypeError(f"fast_init: {cls.__name__}: field names {clash} clash with its code")
    namespace: dict[str, Any] = {"__fi_set": object.__setattr__, "__fi_factory": _FACTORY}
    args, factories = [], []
    for f in fields:
        if f.default is not dataclasses.MISSING:
            namespace[f"__fi_default_{f.name}"] = f.default
            args.append(f"{f.name}=__fi_default_{f.name}")
        elif f.default_factory is not dataclasses.MISSING:
            namespace[f"__fi_factory_{f.name}"] = f.default_factory
            args.append(f"{f.name}=__fi_factory")
            factories.append(
                f"    if {f.name} is __fi_factory:\n        {f.name} = __fi_factory_{f.name}()\n"
            )
        else:
            args.append(f.name)
    values = ", ".join(f"{f.name!r}: {f.name}" for f in fields)
    source = (
        f"def __init__(self, {', '.join(args)}):\n"
        + "".join(factories)
        + f"    __fi_set(self, '__dict__', {{{values}}})\n"
    )
    exec(source, namespace)  # the same technique dataclasses itself uses
    init = namespace["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__module__ = cls.__module__
    init.__doc__ = cls.__init__.__doc__  # type: ignore[misc]
    init.dataclass_init = cls.__init__  # type: ignore[misc]
    setattr(cls, "__init__", init)  # noqa: B010 (mypy refuses assigning a method)
    return cls


__all__ = ["fast_init"]
