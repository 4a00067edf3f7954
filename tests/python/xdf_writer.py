"""An XDF writer made from the specification (github.com/sccn/xdf, "Specifications": the magic "XDF:",
then chunks of [NumLengthBytes][Length][Tag][Content]; tag 1 FileHeader, 2 StreamHeader, 3 Samples,
4 ClockOffset, 6 StreamFooter), for tests that need an XDF file written by something other than dnfkit
(which does not write XDF). tests/python/test_xdf.py checks what libxdf reads of it."""

import struct

import numpy as np

FORMATS = {"float32": "<f4", "double64": "<f8", "int16": "<i2", "int32": "<i4", "int8": "<i1", "int64": "<i8"}


def _varlen(n):
    if n < 256:
        return struct.pack("<BB", 1, n)
    if n < 2 ** 32:
        return struct.pack("<BI", 4, n)
    return struct.pack("<BQ", 8, n)


def _chunk(tag, content):
    body = struct.pack("<H", tag) + content
    return _varlen(len(body)) + body


def stream_header(name, kind, channels, srate, fmt, labels=None, units=None, uid="uid"):
    desc = ""
    if labels is not None:
        desc = "<channels>" + "".join(f"<channel><label>{l}</label><unit>{u}</unit><type>EEG</type></channel>"
                                      for l, u in zip(labels, units)) + "</channels>"
    return (f'<?xml version="1.0"?><info><name>{name}</name><type>{kind}</type><channel_count>{channels}'
            f"</channel_count><nominal_srate>{srate}</nominal_srate><channel_format>{fmt}</channel_format>"
            f"<source_id>{name}-src</source_id><version>1.1000000000000001</version><created_at>1000</created_at>"
            f"<uid>{uid}-{name}</uid><session_id>default</session_id><hostname>lab</hostname><desc>{desc}</desc></info>")


class Writer:
    def __init__(self):
        self.out = bytearray(b"XDF:")
        self.out += _chunk(1, b'<?xml version="1.0"?><info><version>1.0</version></info>')

    def header(self, sid, xml):
        self.out += _chunk(2, struct.pack("<I", sid) + xml.encode())

    def samples(self, sid, fmt, stamps, values, stamped=None):
        """values: samples x channels (numbers) or a list of strings (one channel). stamped[k]
        False: sample k carries no timestamp (the reader takes the previous + 1/srate)."""
        body = bytearray(struct.pack("<I", sid)) + _varlen(len(stamps))
        for k, t in enumerate(stamps):
            if stamped is None or stamped[k]:
                body += struct.pack("<Bd", 8, t)
            else:
                body += struct.pack("<B", 0)
            if fmt == "string":
                text = values[k].encode()
                body += _varlen(len(text)) + text
            else:
                body += np.asarray(values[k], dtype=FORMATS[fmt]).tobytes()
        self.out += _chunk(3, bytes(body))

    def clock_offset(self, sid, collected, offset):
        self.out += _chunk(4, struct.pack("<Idd", sid, collected, offset))

    def footer(self, sid):
        self.out += _chunk(6, struct.pack("<I", sid) + b'<?xml version="1.0"?><info></info>')

    def save(self, path):
        with open(path, "wb") as f:
            f.write(bytes(self.out))
