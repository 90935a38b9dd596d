"""Scenario tables as TOML text, one call a table: ``table("joint", type="revolute",
connects=["ground", "bob"], at=[0.0, 0.0])`` is the text a user writes,

    [[joint]]
    type = "revolute"
    connects = ["ground", "bob"]
    at = [0.0, 0.0]

(strings in double quotes, numbers as Python prints them, lists in brackets)."""


def value(v) -> str:
    """``v`` as a TOML value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(value(x) for x in v) + "]"
    return repr(v)


def table(kind: str, **keys) -> str:
    """A ``[[kind]]`` table of ``keys``, in their order."""
    return f"[[{kind}]]\n" + "".join(f"{k} = {value(v)}\n" for k, v in keys.items())
