"""Cut and damaged files: the reader yields what it can, then raises LogFormatError.

The reference file has 2000 records (1000 raw frames + their JSON) in ~2 KiB chunks. A
cut keeps exactly the messages of the chunks that end before it; damage to one chunk
loses that chunk and nothing else.
"""

from __future__ import annotations

import io
import random
from dataclasses import dataclass

import pytest
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk

from tests.logfile import write_log
from uav_energy.errors import InputError, LogFormatError
from uav_energy.logfile import LogReader


@dataclass(frozen=True)
class ChunkSpan:
    start: int
    end: int
    messages: int


@dataclass(frozen=True)
class Reference:
    data: bytes
    records: list[tuple[str, int, bytes]]
    boundaries: list[int]  # byte offsets where a top-level record ends
    chunks: list[ChunkSpan]
    data_end: int  # offset of the DataEnd record (where the summary section begins after it)

    def kept_by_cut(self, cut: int) -> int:
        return sum(c.messages for c in self.chunks if c.end <= cut)


@pytest.fixture(scope="module")
def ref(tmp_path_factory) -> Reference:
    path = tmp_path_factory.mktemp("ref") / "ref.mcap"
    write_log(path, 1000, chunk_size_bytes=2048)
    data = path.read_bytes()
    stream = io.BytesIO(data)
    boundaries, chunks, data_end = [], [], 0
    start = 8
    for record in StreamReader(stream, emit_chunks=True).records:
        end = stream.tell()
        boundaries.append(end)
        if isinstance(record, Chunk):
            n = sum(isinstance(r, Message) for r in breakup_chunk(record))
            chunks.append(ChunkSpan(start, end, n))
        if type(record).__name__ == "DataEnd":
            data_end = start
        start = end
    with LogReader(path) as reader:
        records = [(r.topic, r.log_time_ns, r.data) for r in reader.records()]
    assert len(records) == 2000 and len(chunks) > 40
    return Reference(data, records, boundaries, chunks, data_end)


def read_all(path):
    """(records read, the LogFormatError raised after them or None)."""
    got = []
    with LogReader(path) as reader:
        try:
            for r in reader.records():
                got.append((r.topic, r.log_time_ns, r.data))
        except LogFormatError as exc:
            return got, exc
    return got, None


def test_a_cut_at_record_boundaries_and_random_offsets_keeps_every_complete_chunk(ref, tmp_path):
    rng = random.Random(20260101)
    boundaries = ref.boundaries[:: max(1, len(ref.boundaries) // 50)]
    cuts = sorted(
        {
            *boundaries,
            *(b - 1 for b in boundaries[::3]),
            *rng.sample(range(len(ref.data)), 40),
            *range(0, 12),
            len(ref.data) - 1,
        }
    )
    path = tmp_path / "cut.mcap"
    previous = 0
    for cut in cuts:
        path.write_bytes(ref.data[:cut])
        got, error = read_all(path)
        assert error is not None, cut
        assert error.path == str(path) and 0 <= error.offset <= cut, (cut, error)
        assert error.readable == len(got)
        assert str(path) in str(error) and f"byte {error.offset}" in str(error)
        assert got == ref.records[: len(got)], cut  # a prefix: nothing invented, nothing skipped
        assert len(got) == ref.kept_by_cut(cut), (cut, str(error))
        assert len(got) >= previous  # monotone in the cut length
        previous = len(got)


def test_the_whole_file_reads_without_error(ref, tmp_path):
    path = tmp_path / "whole.mcap"
    path.write_bytes(ref.data)
    assert read_all(path) == (ref.records, None)


def test_a_cut_between_chunks_names_the_missing_footer(ref, tmp_path):
    path = tmp_path / "cut.mcap"
    path.write_bytes(ref.data[: ref.chunks[10].start])
    got, error = read_all(path)
    assert len(got) == ref.kept_by_cut(ref.chunks[10].start) > 0
    assert error.offset == ref.chunks[10].start
    assert "without the MCAP footer" in str(error) and f"the {len(got)} records before it" in str(
        error
    )


def test_a_cut_inside_a_chunk_says_the_file_was_cut_short(ref, tmp_path):
    chunk = ref.chunks[10]
    path = tmp_path / "cut.mcap"
    path.write_bytes(ref.data[: (chunk.start + chunk.end) // 2])
    got, error = read_all(path)
    assert len(got) == ref.kept_by_cut(chunk.start)
    assert error.offset == chunk.start and "ends inside a CHUNK record" in error.reason
    assert "cut short" in error.reason


def test_summary_of_a_cut_file_counts_what_can_be_read(ref, tmp_path):
    path = tmp_path / "cut.mcap"
    cut = ref.chunks[20].end
    path.write_bytes(ref.data[:cut])
    with LogReader(path) as reader:
        summary = reader.summary()
    assert not summary.has_summary
    assert (
        summary.message_count
        == ref.kept_by_cut(cut)
        == sum(t.message_count for t in summary.topics)
    )
    assert summary.start_log_time_ns == ref.records[0][1]
    assert summary.end_log_time_ns == ref.records[summary.message_count - 1][1]
    assert summary.problem is not None and str(path) in summary.problem
    assert summary.metadata["source"] == "test"


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (b"", "the file is empty"),
        (b"\x89MCA", "ends inside the MCAP magic"),
        (b"PK\x03\x04 this is a zip file, not a log", "not an MCAP file"),
        (b"\x89MCAP0\r\n", "without the MCAP footer"),
    ],
    ids=["empty", "magic cut", "wrong magic", "magic only"],
)
def test_files_with_nothing_readable_raise_with_offset_and_zero_records(tmp_path, content, match):
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    got, error = read_all(path)
    assert got == [] and error.readable == 0 and match in str(error)
    assert error.offset == (8 if content == b"\x89MCAP0\r\n" else 0)
    with LogReader(path) as reader:
        if len(content) < 8 or not content.startswith(b"\x89MCAP0"):
            with pytest.raises(LogFormatError, match=match):
                reader.summary()
        else:
            assert reader.summary().message_count == 0 and match in reader.summary().problem


def test_a_missing_file_is_the_projects_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot open the log"):
        LogReader(tmp_path / "nope.mcap")


def _flip(data: bytes, at: int) -> bytes:
    return data[:at] + bytes([data[at] ^ 0x5A]) + data[at + 1 :]


def _without_chunk(ref: Reference, index: int) -> list[tuple[str, int, bytes]]:
    before = sum(c.messages for c in ref.chunks[:index])
    return ref.records[:before] + ref.records[before + ref.chunks[index].messages :]


def test_a_flipped_byte_in_a_chunk_of_a_finished_file_loses_that_chunk_only(ref, tmp_path):
    chunk = ref.chunks[7]
    path = tmp_path / "flipped.mcap"
    path.write_bytes(_flip(ref.data, (chunk.start + chunk.end) // 2))
    got, error = read_all(path)
    assert got == _without_chunk(ref, 7)
    assert error.offset == chunk.start and "damaged chunk" in error.reason
    assert error.readable == len(ref.records) - chunk.messages


def test_a_flipped_byte_in_a_chunk_of_an_unfinished_file_is_skipped_and_reading_goes_on(
    ref, tmp_path
):
    chunk = ref.chunks[7]
    path = tmp_path / "flipped.mcap"
    path.write_bytes(_flip(ref.data, (chunk.start + chunk.end) // 2)[: ref.chunks[30].end])
    got, error = read_all(path)
    assert got == _without_chunk(ref, 7)[: ref.kept_by_cut(ref.chunks[30].end) - chunk.messages]
    assert error.offset == chunk.start and "more problems further on" in error.reason


def test_damage_to_the_chunk_defining_a_channel_is_reported_not_silent(ref, tmp_path):
    first = ref.chunks[0]  # defines /mavlink/raw (and holds its first message)
    path = tmp_path / "flipped.mcap"
    path.write_bytes(_flip(ref.data, (first.start + first.end) // 2)[: ref.chunks[5].end])
    got, error = read_all(path)
    # an unfinished file has no summary repeating the channel records, so the later raw
    # frames cannot be attributed to a topic: they are counted and reported
    kept = [r for r in ref.records[: ref.kept_by_cut(ref.chunks[5].end)] if r[0] != "/mavlink/raw"]
    assert got == kept and error.offset == first.start and "damaged chunk" in error.reason
    assert "more problems further on" in error.reason
    with LogReader(path) as reader:
        assert "damaged chunk" in reader.summary().problem


def test_a_flipped_byte_in_the_summary_section_falls_back_to_reading_the_file_through(
    ref, tmp_path
):
    path = tmp_path / "flipped.mcap"
    path.write_bytes(_flip(ref.data, len(ref.data) - 200))
    got, error = read_all(path)
    assert got == ref.records
    assert "summary section fails its CRC" in error.reason and error.readable == len(ref.records)
    with LogReader(path) as reader:
        assert not reader.summary().has_summary


@pytest.mark.parametrize("finished", [True, False], ids=["finished", "unfinished"])
def test_random_flipped_bytes_never_raise_anything_but_log_format_error(ref, tmp_path, finished):
    rng = random.Random(7 if finished else 8)
    data = ref.data if finished else ref.data[: ref.data_end]
    full = ref.records
    path = tmp_path / "flipped.mcap"
    for at in rng.sample(range(len(data)), 60):
        path.write_bytes(_flip(data, at))
        got, error = read_all(path)
        if error is None:
            assert got == full, at
        else:
            assert str(path) in str(error) and error.readable == len(got)
            remaining = iter(full)  # what was read is a subsequence of the original
            assert all(any(r == x for x in remaining) for r in got), at


def test_random_garbage_after_the_magic_raises_log_format_error(tmp_path):
    rng = random.Random(3)
    path = tmp_path / "garbage.mcap"
    for n in (1, 9, 100, 5000):
        path.write_bytes(b"\x89MCAP0\r\n" + rng.randbytes(n))
        got, error = read_all(path)
        assert got == [] and error is not None


def test_two_queries_interleaved_on_an_unfinished_file_do_not_disturb_each_other(ref, tmp_path):
    path = tmp_path / "cut.mcap"
    path.write_bytes(ref.data[: ref.chunks[12].end])
    expected = ref.records[: ref.kept_by_cut(ref.chunks[12].end)]
    with LogReader(path) as reader:
        a, b = reader.records(), reader.records()
        got_a, got_b = [], []
        with pytest.raises(LogFormatError):
            while True:
                got_a.append(next(a))
                got_b.append(next(b))
    assert [(r.topic, r.log_time_ns, r.data) for r in got_a] == expected
    assert [(r.topic, r.log_time_ns, r.data) for r in got_b] == expected


def test_a_damaged_metadata_record_is_said_in_the_summary_not_swallowed(tmp_path):
    from uav_energy.logfile import LogWriter
    from uav_energy.logfile.reader import LogReader

    path = tmp_path / "m.mcap"
    with LogWriter(path, source="test", metadata={"mission": "survey"}):
        pass
    data = bytearray(path.read_bytes())
    at = data.find(b"uav_energy")  # the metadata record's name, near the start
    assert at > 0
    data[at - 13] = 0x01  # the record's opcode (1 + 8 + 4 bytes before the name): not METADATA
    path.write_bytes(bytes(data))
    with LogReader(path) as r:
        s = r.summary()
    assert "metadata record cannot be read" in (s.problem or "")
    assert "mission" not in s.metadata
