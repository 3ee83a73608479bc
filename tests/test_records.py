"""fast_init: a frozen dataclass with a cheaper __init__ is the same record (fields and
their order, equality, hash, repr, pickling, replace) and stays frozen."""

from __future__ import annotations

import dataclasses
import pickle
from dataclasses import FrozenInstanceError, InitVar, dataclass, field

import pytest

from uav_energy import samples
from uav_energy.estimator import prediction
from uav_energy.records import fast_init


def _records() -> list[type]:
    out = []
    for module in (samples, prediction):
        for obj in vars(module).values():
            if isinstance(obj, type) and hasattr(obj.__init__, "dataclass_init"):
                out.append(obj)
    return out


RECORDS = _records()


def test_the_monitors_records_use_it():
    names = {c.__name__ for c in RECORDS}
    assert {"RotorSample", "PositionSample", "BatterySample", "Prediction", "Band"} <= names
    assert {"MotorState", "PackWells", "Alert"} <= names


@pytest.mark.parametrize("cls", RECORDS, ids=lambda c: c.__name__)
def test_a_record_is_the_one_the_dataclass_init_makes(cls):
    fields = dataclasses.fields(cls)
    values = [(i, f"v{i}") for i in range(len(fields))]  # distinct, hashable, any type
    stock = object.__new__(cls)
    cls.__init__.dataclass_init(stock, *values)
    for made in (cls(*values), cls(**{f.name: v for f, v in zip(fields, values, strict=True)})):
        assert list(made.__dict__.items()) == list(stock.__dict__.items())
        assert made == stock and hash(made) == hash(stock) and repr(made) == repr(stock)
        assert pickle.loads(pickle.dumps(made)) == made
        assert dataclasses.replace(made, **{fields[0].name: "x"}) != made
    required = [f for f in fields if f.default is dataclasses.MISSING]
    short = cls(*values[: len(required)])  # the defaults
    stock_short = object.__new__(cls)
    cls.__init__.dataclass_init(stock_short, *values[: len(required)])
    assert short == stock_short
    with pytest.raises(FrozenInstanceError):
        setattr(short, fields[0].name, 1)
    with pytest.raises(TypeError):
        cls(*values, "one too many")


def test_default_factories_give_a_new_value_each_time():
    @fast_init
    @dataclass(frozen=True)
    class R:
        a: int
        xs: list[int] = field(default_factory=list)

    one, two = R(1), R(2)
    assert one.xs == [] and one.xs is not two.xs
    assert R(3, [4]).xs == [4]


def test_field_names_like_the_generated_codes_helpers_are_plain_fields():
    @fast_init
    @dataclass(frozen=True)
    class R:
        _set: int
        _FACTORY: list[int] = field(default_factory=list)
        _default_x: int = 3

    r = R(1)
    assert (r._set, r._FACTORY, r._default_x) == (1, [], 3)
    assert R(1, [2], 4) == R(_set=1, _FACTORY=[2], _default_x=4)


def test_what_it_does_not_take_is_refused_at_the_class():
    @dataclass
    class Mutable:
        a: int

    @dataclass(frozen=True, slots=True)
    class Slotted:
        a: int

    @dataclass(frozen=True)
    class Post:
        a: int

        def __post_init__(self) -> None:
            pass

    @dataclass(frozen=True)
    class KwOnly:
        a: int = field(kw_only=True)

    @dataclass(frozen=True)
    class NoInit:
        a: int = field(init=False, default=1)

    @dataclass(frozen=True)
    class WithInitVar:
        a: int
        b: InitVar[int]

    @dataclass(frozen=True)
    class NamedSelf:
        self: int

    named_like_its_code = dataclasses.make_dataclass("C", [("__fi_set", int)], frozen=True)

    for cls in (
        Mutable,
        Slotted,
        Post,
        KwOnly,
        NoInit,
        WithInitVar,
        NamedSelf,
        named_like_its_code,
        int,
    ):
        with pytest.raises(TypeError):
            fast_init(cls)
