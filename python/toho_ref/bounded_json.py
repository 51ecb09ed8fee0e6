"""The JSON limits the C++ reader applies (weights_format/bounded_json.hpp), so that the two
readers accept the same files: no NUL byte, nesting at most MAX_DEPTH deep, one value."""
MAX_DEPTH = 64


def check_json_text(text: str) -> None:
    """Raises ValueError (its message as the C++ one's) for a NUL byte or nesting deeper than
    MAX_DEPTH; a plain scan, before json.loads, whose recursion would fail far deeper."""
    nul = text.find("\0")
    if nul >= 0:
        raise ValueError(f"a NUL byte at offset {nul}")
    depth, in_string, escaped = 0, False, False
    for c in text:
        if in_string:
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
        elif c in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                raise ValueError(f"JSON nested deeper than {MAX_DEPTH} levels (the limit for every JSON toho reads)")
        elif c in "]}":
            depth -= 1
