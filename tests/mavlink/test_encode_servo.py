"""Motor commands out: SERVO_OUTPUT_RAW carries every output in us as uint16, with 0 for
an output that is not there, and survives the wire (pack, parse) unchanged."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from uav_energy.mavlink import encode
from uav_energy.mavlink.dialect import mavlink


def _wire(msg: mavlink.MAVLink_message) -> mavlink.MAVLink_message:
    link = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    return link.decode(bytearray(msg.pack(link)))


def _outputs(msg: mavlink.MAVLink_message) -> list[int]:
    return [getattr(msg, f"servo{k}_raw") for k in range(1, 17)]


def test_fourteen_outputs_fill_servo1_to_14_and_the_rest_are_unused():
    pwm = [982, 1500.4, 1954, 1000] + [0] * 10
    msg = _wire(encode.servo_output_raw(time_usec=65_841_737, port=0, outputs_us=pwm))
    assert msg.get_type() == "SERVO_OUTPUT_RAW" and msg.port == 0
    assert msg.time_usec == 65_841_737
    assert _outputs(msg) == [982, 1500, 1954, 1000] + [0] * 12


def test_nan_negative_and_huge_outputs_are_clamped_to_uint16_with_nan_unused():
    msg = encode.servo_output_raw(
        time_usec=0, port=2, outputs_us=[math.nan, -5.0, 70_000.0, math.inf] + [1500.0] * 14
    )
    assert _outputs(msg) == [0, 0, 65535, 65535] + [1500] * 12  # more than 16: cut
    assert msg.port == 2


def test_time_usec_wraps_at_2_to_the_32_as_the_uint32_field_does():
    msg = encode.servo_output_raw(time_usec=2**32 + 5, port=0, outputs_us=[])
    assert msg.time_usec == 5 and _outputs(msg) == [0] * 16


@given(st.lists(st.integers(min_value=0, max_value=65535), max_size=16))
def test_whole_microseconds_round_trip_through_the_wire(values):
    msg = _wire(encode.servo_output_raw(time_usec=123, port=1, outputs_us=values))
    assert _outputs(msg) == values + [0] * (16 - len(values))
