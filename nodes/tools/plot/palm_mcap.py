"""Reads palm's MCAP recordings (palm_record) in Python, with no dependency beyond Debian's
python3-zstandard: the summary and its index (schemas, channels, statistics, chunk indexes,
metadata and attachment indexes, found from the footer), the metadata records and attachments (the
recording's origin), and every message, decoded from its CDR bytes with the schema the file
carries (palm's IDL, omgidl), into a dict of the IDL's field names.

    import palm_mcap
    rec = palm_mcap.Recording("run.mcap")
    rec.metadata["palm"]["palm_commit"]        # the recording's origin (docs/recording.md)
    rec.attachments[0].name, rec.attachments[0].data
    for m in rec.messages(topics={"palm/object/state"}):
        m.topic, m.log_time, m.publish_time, m.value["x"]   # value: decoded by the file's schema

A complete file is read through its index: each chunk found from the summary's chunk indexes
(their offsets, lengths and compression), read and checked (zstd or none, CRC-32). A file cut short (a recorder killed: no summary) is read record by record from the
start up to its last complete record; `rec.complete` says which. A malformed file raises
McapError. The decoder covers the IDL palm writes (module, enum, @final struct, the integer and
floating types, boolean, bounded string, fixed arrays, comments): XCDR1, little endian, the 4-byte
encapsulation header, each primitive aligned to its size from the byte after the header.

Also a command: `python3 palm_mcap.py FILE.mcap` prints the origin and the per-topic counts as one
JSON object.
"""

import collections
import json
import re
import struct
import sys
import zlib

MAGIC = b"\x89MCAP0\r\n"

Message = collections.namedtuple("Message", "topic schema sequence log_time publish_time data value")
Attachment = collections.namedtuple("Attachment", "name media_type log_time create_time data")
Channel = collections.namedtuple("Channel", "id schema_id topic message_encoding metadata")
Schema = collections.namedtuple("Schema", "id name encoding data")


class McapError(Exception):
    """A file that is not MCAP, or a record that does not read (a CRC, a field past its record)."""


class _Fields:
    """Little-endian fields of one record, bounds-checked."""

    def __init__(self, b, at=0, end=None):
        self.b, self.at, self.end = b, at, len(b) if end is None else end

    def take(self, fmt):
        n = struct.calcsize("<" + fmt)
        if self.at + n > self.end:
            raise McapError("a field runs past the end of its record")
        v = struct.unpack_from("<" + fmt, self.b, self.at)
        self.at += n
        return v[0] if len(v) == 1 else v

    def raw(self, n):
        if self.at + n > self.end:
            raise McapError("a field runs past the end of its record")
        v = self.b[self.at:self.at + n]
        self.at += n
        return v

    def string(self):
        return self.raw(self.take("I")).decode("utf-8", "replace")

    def string_map(self):
        n = self.take("I")
        end = self.at + n
        if end > self.end:
            raise McapError("a map runs past the end of its record")
        sub, out = _Fields(self.b, self.at, end), {}
        while sub.at < end:
            k = sub.string()
            out[k] = sub.string()
        self.at = end
        return out


def _records(b, at, end):
    """(opcode, content start, content end) of each complete record in b[at:end]; stops at a record
    cut short (a file whose writer was killed)."""
    while at + 9 <= end:
        op, n = struct.unpack_from("<BQ", b, at)
        if at + 9 + n > end:
            return
        yield op, at + 9, at + 9 + n
        at += 9 + n


def _chunk_records(b, start, end):
    """The records of the Chunk record b[start:end], decompressed and checked."""
    f = _Fields(b, start, end)
    f.take("QQ")  # start and end time
    size, crc = f.take("QI")
    compression = f.string()
    packed = f.raw(f.take("Q"))
    if compression == "zstd":
        import zstandard
        try:
            plain = zstandard.ZstdDecompressor().decompress(packed, max_output_size=size)
        except zstandard.ZstdError as e:
            raise McapError(f"a zstd chunk does not decompress: {e}")
    elif compression == "":
        plain = bytes(packed)
    else:
        raise McapError(f"a chunk compressed with '{compression}' (zstd or none are read)")
    if len(plain) != size:
        raise McapError("a chunk's records are not its stated size")
    if crc != 0 and zlib.crc32(plain) & 0xffffffff != crc:
        raise McapError("a chunk's CRC does not match its records")
    return plain


class Recording:
    """An MCAP file, read whole into memory (a run's recording is megabytes)."""

    def __init__(self, path):
        with open(path, "rb") as f:
            self.bytes = f.read()
        b = self.bytes
        if not b.startswith(MAGIC):
            raise McapError(f"{path}: not an MCAP file (no magic)")
        self.path = path
        self.schemas, self.channels = {}, {}
        self.metadata, self.attachments = {}, []
        self.statistics = None
        self.chunk_indexes = []  # (start time, end time, offset, length, compression)
        self.complete = len(b) >= 8 + 9 + 28 and b.endswith(MAGIC)
        self._decoders = {}
        if self.complete:
            self._read_summary()
        else:
            self._scan_data()

    # --- the summary and its indexes -------------------------------------------------------
    def _read_summary(self):
        b = self.bytes
        footer = len(b) - 8 - 29
        op, n = struct.unpack_from("<BQ", b, footer)
        if op != 0x02 or n != 20:
            raise McapError(f"{self.path}: no footer before the closing magic")
        summary_start, _summary_offsets, _crc = struct.unpack_from("<QQI", b, footer + 9)
        if summary_start == 0:  # a complete file without a summary: read it from the start
            self._scan_data()
            return
        for op, s, e in _records(b, summary_start, footer):
            f = _Fields(b, s, e)
            if op == 0x03:
                self._schema(f)
            elif op == 0x04:
                self._channel(f)
            elif op == 0x08:  # Chunk Index
                start, end, offset, length = f.take("QQQQ")
                f.raw(f.take("I"))  # message index offsets
                f.take("Q")
                self.chunk_indexes.append((start, end, offset, length, f.string()))
            elif op == 0x0B:  # Statistics
                count, schemas, channels, attachments, metadata, chunks, first, last = f.take("QHIIIIQQ")
                self.statistics = {"messages": count, "schemas": schemas, "channels": channels,
                                   "attachments": attachments, "metadata": metadata, "chunks": chunks,
                                   "message_start_time": first, "message_end_time": last}
            elif op == 0x0D:  # Metadata Index: the record at offset
                offset, length = f.take("QQ")
                self._one(offset, length, 0x0C)
            elif op == 0x0A:  # Attachment Index
                offset, length = f.take("QQ")
                self._one(offset, length, 0x09)

    def _one(self, offset, length, want):
        b = self.bytes
        if offset + length > len(b) or length < 9:
            raise McapError(f"{self.path}: an index points past the file")
        op, n = struct.unpack_from("<BQ", b, offset)
        if op != want or 9 + n != length:
            raise McapError(f"{self.path}: an index points at no record of its kind")
        self._record(op, offset + 9, offset + length)

    # --- record by record, from the start ----------------------------------------------------
    def _scan_data(self):
        self._scanned = []  # messages in file order, for a file without an index
        for op, s, e in _records(self.bytes, 8, len(self.bytes)):
            if op == 0x02:
                break
            if op == 0x0F:  # DataEnd: the summary repeats what came before
                break
            self._record(op, s, e, in_data=True)

    def _record(self, op, s, e, in_data=False):
        f = _Fields(self.bytes, s, e)
        if op == 0x03:
            self._schema(f)
        elif op == 0x04:
            self._channel(f)
        elif op == 0x0C:
            name = f.string()
            self.metadata[name] = f.string_map()
        elif op == 0x09:
            log_time, create_time = f.take("QQ")
            name, media_type = f.string(), f.string()
            data = f.raw(f.take("Q"))
            covered = f.at - s
            crc = f.take("I")
            if crc != 0 and zlib.crc32(self.bytes[s:s + covered]) & 0xffffffff != crc:
                raise McapError(f"{self.path}: attachment {name}: its CRC does not match")
            self.attachments.append(Attachment(name, media_type, log_time, create_time, bytes(data)))
        elif in_data and op == 0x05:
            self._scanned.append(self._message(self.bytes, s, e))
        elif in_data and op == 0x06:
            plain = _chunk_records(self.bytes, s, e)
            for op2, s2, e2 in _records(plain, 0, len(plain)):
                if op2 == 0x05:
                    self._scanned.append(self._message(plain, s2, e2))
                elif op2 == 0x03:
                    self._schema(_Fields(plain, s2, e2))
                elif op2 == 0x04:
                    self._channel(_Fields(plain, s2, e2))

    def _schema(self, f):
        sid = f.take("H")
        name, encoding = f.string(), f.string()
        self.schemas[sid] = Schema(sid, name, encoding, f.raw(f.take("I")).decode("utf-8", "replace"))

    def _channel(self, f):
        cid, sid = f.take("HH")
        topic, encoding = f.string(), f.string()
        self.channels[cid] = Channel(cid, sid, topic, encoding, f.string_map())

    def _message(self, b, s, e):
        f = _Fields(b, s, e)
        cid, seq, log_time, publish_time = f.take("HIQQ")
        return cid, seq, log_time, publish_time, bytes(b[f.at:e])

    # --- messages ------------------------------------------------------------------------
    def messages(self, topics=None, decode=True):
        """Every message (of `topics`, a set of topic names, when given) as a Message, in file order:
        chunk by chunk as the index places them for a complete file, record by record otherwise. `value` is the
        decoded dict (None when decode is False or the bytes do not decode)."""
        if self.complete and self.statistics is not None:
            raw = []
            for _start, _end, offset, length, _compression in sorted(self.chunk_indexes, key=lambda c: c[2]):
                op, n = struct.unpack_from("<BQ", self.bytes, offset)
                if op != 0x06 or 9 + n != length:
                    raise McapError(f"{self.path}: a chunk index points at no chunk")
                plain = _chunk_records(self.bytes, offset + 9, offset + length)
                raw += [self._message(plain, s, e) for op2, s, e in _records(plain, 0, len(plain)) if op2 == 0x05]
        else:
            raw = self._scanned
        for cid, seq, log_time, publish_time, data in raw:
            c = self.channels.get(cid)
            if c is None:
                raise McapError(f"{self.path}: a message of unknown channel {cid}")
            if topics is not None and c.topic not in topics:
                continue
            schema = self.schemas.get(c.schema_id)
            value = self.decode(schema, data) if decode and schema is not None else None
            yield Message(c.topic, schema.name if schema else None, seq, log_time, publish_time, data, value)

    def decode(self, schema, data):
        """A message's CDR bytes as a dict by `schema` (a Schema of this file); None when they do
        not decode."""
        key = (schema.id, schema.name)
        if key not in self._decoders:
            self._decoders[key] = CdrDecoder(schema.data, schema.name) if schema.encoding == "omgidl" else None
        d = self._decoders[key]
        return d.decode(data) if d is not None else None

    def origin(self):
        """The metadata as one dict: {record name: {key: value}}, and the attachments' names."""
        return {"metadata": self.metadata, "attachments": [{"name": a.name, "media_type": a.media_type,
                                                            "bytes": len(a.data)} for a in self.attachments]}


# --- palm's IDL and its CDR ------------------------------------------------------------------
_PRIMITIVES = {
    "boolean": "?", "octet": "B", "char": "b", "short": "h", "unsigned short": "H", "long": "i",
    "unsigned long": "I", "long long": "q", "unsigned long long": "Q", "float": "f", "double": "d",
    "int8": "b", "uint8": "B", "int16": "h", "uint16": "H", "int32": "i", "uint32": "I", "int64": "q",
    "uint64": "Q",
}


def parse_idl(text):
    """{"module::Struct": [(field, type, array length or None)], ...} and the enums' names of an
    IDL text of the kind palm writes."""
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"@\w+(\([^)]*\))?", "", text)
    structs, enums, scope = {}, set(), []
    tokens = re.findall(r"[A-Za-z_][A-Za-z0-9_]*(?:::[A-Za-z_][A-Za-z0-9_]*)*|<\s*\d+\s*>|\[\s*\d+\s*\]|[{};,]", text)
    i = 0
    while i < len(tokens):
        t = tokens[i]
        if t == "module":
            scope.append(tokens[i + 1])
            i += 3  # module NAME {
        elif t == "enum":
            enums.add("::".join(scope + [tokens[i + 1]]))
            while tokens[i] != "}":
                i += 1
            i += 2  # } ;
        elif t == "struct":
            name = "::".join(scope + [tokens[i + 1]])
            i += 3
            fields = []
            while tokens[i] != "}":
                decl = []
                while tokens[i] != ";":
                    decl.append(tokens[i])
                    i += 1
                i += 1
                length = None
                if decl[-1].startswith("["):
                    length = int(decl.pop().strip("[] "))
                fname = decl.pop()
                ftype = " ".join(d for d in decl if not d.startswith("<"))
                fields.append((fname, ftype, length))
            structs[name] = fields
            i += 2  # } ;
        elif t == "}":
            scope.pop()
            i += 2 if i + 1 < len(tokens) and tokens[i + 1] == ";" else 1
        else:
            i += 1
    return structs, enums


class CdrDecoder:
    """Decodes one struct type of an IDL text from XCDR1 little-endian bytes."""

    def __init__(self, idl, type_name):
        self.structs, self.enums = parse_idl(idl)
        if type_name not in self.structs:
            raise McapError(f"the schema has no struct {type_name}")
        self.type_name = type_name

    def decode(self, data):
        if len(data) < 4 or data[0] != 0x00 or data[1] != 0x01:  # CDR_LE
            return None
        try:
            value, _ = self._struct(self.type_name, data, 4)
        except (struct.error, IndexError, KeyError, UnicodeDecodeError):
            return None
        return value

    def _resolve(self, ftype, scope):
        if ftype in self.structs or ftype in self.enums:
            return ftype
        q = scope.rsplit("::", 1)[0] + "::" + ftype if "::" in scope else ftype
        return q if (q in self.structs or q in self.enums) else ftype

    def _struct(self, name, b, at):
        out = {}
        for fname, ftype, length in self.structs[name]:
            if length is None:
                out[fname], at = self._one(self._resolve(ftype, name), b, at)
            else:
                items = []
                for _ in range(length):
                    v, at = self._one(self._resolve(ftype, name), b, at)
                    items.append(v)
                out[fname] = items
        return out, at

    def _prim(self, code, b, at):
        size = struct.calcsize(code)
        at += (size - (at - 4) % size) % size
        if at + size > len(b):
            raise IndexError("past the end")
        return struct.unpack_from("<" + code, b, at)[0], at + size

    def _one(self, ftype, b, at):
        if ftype in self.structs:
            return self._struct(ftype, b, at)
        if ftype in self.enums:
            return self._prim("I", b, at)
        if ftype == "string":
            n, at = self._prim("I", b, at)
            if at + n > len(b):
                raise IndexError("past the end")
            return bytes(b[at:at + n]).rstrip(b"\0").decode("utf-8"), at + n
        return self._prim(_PRIMITIVES[ftype], b, at)


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        print("usage: palm_mcap.py FILE.mcap\nPrints the recording's origin (metadata, attachments), whether it is "
              "complete and its messages per topic, as one JSON object.")
        return 0 if len(argv) == 2 else 2
    rec = Recording(argv[1])
    counts = collections.Counter(m.topic for m in rec.messages(decode=False))
    print(json.dumps(dict(rec.origin(), complete=rec.complete, per_topic=dict(sorted(counts.items())))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
