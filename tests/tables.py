"""CSV text of a table of numbers, shared by the tests that build measurement files."""


def csv_text(header, rows):
    """``header`` (one line) and one line per row, each number as ``repr(float)`` (which reads
    back as the same float), ending with a line end."""
    return header + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows) + "\n"
