"""How problems are worded: lists of problems and names, and quoted values,
cut to a readable length."""

# Messages list at most this many problems, and cut a quoted value at this length:
# a model of 200000 bodies must not give a 3 MB line.
MAX_LISTED_PROBLEMS = 20
MAX_QUOTED_CHARACTERS = 80


def problem_lines(problems) -> str:
    """'  - problem' lines, the first MAX_LISTED_PROBLEMS of them and a count of the rest."""
    lines = [f"  - {p}" for p in problems[:MAX_LISTED_PROBLEMS]]
    if len(problems) > MAX_LISTED_PROBLEMS:
        lines.append(f"  ... and {len(problems) - MAX_LISTED_PROBLEMS} more (fix these first)")
    return "\n".join(lines)


def shortened(text: str, limit: int = MAX_QUOTED_CHARACTERS) -> str:
    """`text`, its middle cut out when longer than `limit` characters."""
    if len(text) <= limit:
        return text
    half = (limit - 5) // 2
    return f"{text[:half]} ... {text[-half:]}"


def listed(names, limit: int = 8) -> str:
    """'a, b, c' of the first `limit` names and a count of the rest."""
    names = list(names)
    text = ", ".join(shortened(str(n), 40) for n in names[:limit])
    return text + (f" and {len(names) - limit} more" if len(names) > limit else "")
