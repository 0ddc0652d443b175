"""Mission text -> ``fctl.dsl.ast.Mission``, or located errors for everything a user got wrong.

The grammar is ``mission.lark`` (LALR, contextual lexer, positions propagated). Every syntax
error becomes a ``SourceError`` (``path:line:col: error: message``, the line and a caret); the
message comes from, in order: a few targeted rules (a misspelt keyword gets ``did you mean``),
the table of example errors in ``fctl.dsl.syntax_examples``, and a generic "expected ..." list.
After an error the parser blanks the statement and parses again, so one run reports every
broken statement of a file (up to ``MAX_ERRORS``), as an ``ErrorGroup`` when there are several.

Inputs that could make a parser slow or crash are refused first, each with a location: a file
over ``MAX_BYTES``, a line over ``MAX_LINE`` characters, nesting deeper than ``MAX_DEPTH``,
non-UTF-8 bytes (``read_mission``), numbers that are not finite or absurdly large.

Typical use::

    mission = parse_mission(Path("fig7.mission").read_text(), "fig7.mission")
    mission = parse_mission(read_mission(path), str(path))   # with the UTF-8 check
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

from lark import Lark, Token, Tree
from lark.exceptions import GrammarError, UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from fctl.dsl import ast
from fctl.dsl.diagnostics import suggest
from fctl.dsl.grammar import event_grammar, grammar_conflict, registry_key
from fctl.dsl.syntax_examples import SYNTAX_EXAMPLES
from fctl.dsl.transform import TreeBuilder
from fctl.dsl.units import UNITS
from fctl.errors import ErrorGroup, FctlError, PathError, SourceError, Span

# Limits that keep a hostile or broken file from costing more than a moment, far beyond any
# real mission (the shipped ones are a few kB with lines under 120 characters).
# Parsing runs at about 100 kB/s, so the largest file takes about a second; a line holds
# about 250 start poses.
MAX_BYTES = 100_000
MAX_LINE = 4000
# Depth of the parse tree; a guard nested 25 levels deep stays within it, and every recursive
# walk over the tree (transformer, formatter, checks) stays far from Python's recursion limit.
# Redundant parentheses add no depth.
MAX_DEPTH = 64
# After this many syntax errors in one file, the rest are most likely consequences.
MAX_ERRORS = 20

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_CONTINUES = re.compile(r"then\b")
BLEND_SYNTAX = "blend lists its terms after 'of': 'blend alpha_s=0.5 of avoid, serial'"

# How terminals of the grammar read in "expected ..." messages; keywords read as themselves.
_TERMINAL_TEXT = {
    "QUANTITY": "a number",
    "NAME": "a name",
    "STRING": 'a quoted "text"',
    "_NL": "the end of the line",
    "_THEN": "'then'",
    "$END": "the end of the file",
}


class _AlwaysName:
    """Post-lexer that makes every lexer state match whole words.

    With it, ``paralel`` reaches the parser as one NAME token wherever it appears, and the
    error can say "did you mean parallel?" instead of failing on a single letter.
    """

    always_accept = ("NAME",)

    def process(self, stream: Any) -> Any:
        return stream


@dataclass(frozen=True)
class _Grammar:
    lark: Lark
    keywords: frozenset[str]  # every keyword spelled like a name
    # The keywords a parameter's value may not be: all but those that only open a statement
    # (``frame=world`` is the word; ``d0= until obstacle`` a value left out).
    value_keywords: frozenset[str]
    statement_keywords: tuple[str, ...]  # the keywords a statement can start with
    terminal_text: dict[str, str]
    examples: tuple[tuple[str, tuple[Any, ...]], ...]  # message, signatures of its examples
    event_rules: dict[str, str]  # generated rule -> event name


def _grammar() -> _Grammar:
    """The grammar for the events registered now (built once per set of events)."""
    return _build(registry_key())


# A few sets of events per process at most: the built-ins, and those of the user files used.
@lru_cache(maxsize=8)
def _build(key: tuple[Any, ...]) -> _Grammar:
    source = event_grammar()
    try:
        lark = Lark(
            source.text,
            parser="lalr",
            lexer="contextual",
            propagate_positions=True,
            maybe_placeholders=False,
            start=["start", "override_value"],
            postlex=_AlwaysName(),
        )
    except GrammarError as err:
        raise grammar_conflict(str(err).strip().splitlines()[0]) from None
    text: dict[str, str] = {}
    keywords: set[str] = set()
    for term in lark.terminals:
        if term.pattern.type == "str":
            value = term.pattern.value
            text[term.name] = f"'{value}'"
            if _NAME.fullmatch(value):
                keywords.add(value)
        else:
            text[term.name] = _TERMINAL_TEXT.get(term.name, term.name.lower())
    text.update(_TERMINAL_TEXT)
    start = lark.parse_interactive("", start="start").accepts()
    statement = tuple(
        sorted(
            text[t].strip("'")
            for t in start
            if t in text and t != "NAME" and text[t].startswith("'")
        )
    )
    signatures = []
    for message, examples in SYNTAX_EXAMPLES:
        sigs = []
        for example in examples:
            try:
                lark.parse(example, start="start")
            except UnexpectedInput as err:
                sigs.append(_signature(err))
        signatures.append((message, tuple(sigs)))
    inline = frozenset(keywords - set(statement))
    return _Grammar(
        lark, frozenset(keywords), inline, statement, text, tuple(signatures), dict(source.rules)
    )


def statement_keywords() -> tuple[str, ...]:
    """The keywords a statement can start with (for "did you mean" on an unknown word)."""
    return _grammar().statement_keywords


def reserved_words() -> frozenset[str]:
    """The keywords of the language (a mode may not be named after one)."""
    return _grammar().keywords


def parse_mission(text: str, path: str = "<mission>", *, base_dir: Path | None = None) -> ast.Mission:
    """Parse a mission; raises SourceError (one error) or ErrorGroup (several).

    The mission's ``use`` statements are loaded first (``fctl.dsl.uses``), so that the events
    they register can be parsed; relative paths start at ``base_dir`` (default: the folder of
    ``path`` when it names a file).
    """
    text = normalise(text)
    _check_size(text, path)
    from fctl.dsl.uses import load_uses, use_statements

    uses = use_statements(text, path)
    if uses:
        if base_dir is None and Path(path).is_file():
            base_dir = Path(path).parent
        load_uses(uses, text, base_dir)
    return parse_tree(text, path)


def normalise(text: str) -> str:
    """The text as the parser reads it: no byte-order mark, newlines as ``\\n``."""
    return text.lstrip("\ufeff").replace("\r\n", "\n").replace("\r", "\n")


# Inside ``reuse_parses``: the missions parsed so far, by text, path and events registered.
_REUSED: dict[tuple[Any, ...], ast.Mission] | None = None


@contextmanager
def reuse_parses() -> Iterator[None]:
    """Parse each mission text once while inside (a batch's group compiles one text per run).

    Safe because the tree is made of frozen dataclasses and tuples, and the key holds everything
    the parse reads: the text, its path and the grammar's events. Only successful parses are kept.
    """
    global _REUSED
    outer, _REUSED = _REUSED, {} if _REUSED is None else _REUSED
    try:
        yield
    finally:
        _REUSED = outer


def parse_tree(text: str, path: str) -> ast.Mission:
    """Parse normalised text with the events registered now; loads no ``use``."""
    if _REUSED is None:
        return _parse_tree(text, path)
    key = (text, path, registry_key())
    mission = _REUSED.get(key)
    if mission is None:
        mission = _REUSED[key] = _parse_tree(text, path)
    return mission


def _parse_tree(text: str, path: str) -> ast.Mission:
    tree = _parse_collecting(text, path, "start")
    grammar = _grammar()
    builder = TreeBuilder(path, text, grammar.value_keywords, grammar.event_rules)
    mission = builder.transform(tree)
    raise_errors(builder.errors)
    return replace(mission, path=path, source=text)


def intact_mission(
    text: str, path: str
) -> tuple[ast.Mission | None, list[FctlError]] | None:
    """The mission of the statements that parse alone, with the other statements blanked.

    None when no statement fails alone (the text fails only as a whole) or when the rest
    still does not parse; otherwise the mission (None when building it failed) and the errors
    the tree builder found. Blanked lines stay as empty lines, so every position is kept.
    """
    grammar = _grammar()
    lines = text.split("\n")
    broken = 0
    for offset, chunk in _statements(text):
        try:
            grammar.lark.parse(chunk, start="start")
        except UnexpectedInput:
            broken += 1
            for i in range(offset, offset + chunk.count("\n") + 1):
                lines[i] = ""
    if not broken:
        return None
    rest = "\n".join(lines)
    try:
        tree = grammar.lark.parse(rest, start="start")
    except UnexpectedInput:
        return None
    if _depth_error(tree, path, lines) is not None:
        return None
    builder = TreeBuilder(path, text, grammar.value_keywords, grammar.event_rules)
    try:
        mission = builder.transform(tree)
    except FctlError:
        return None, list(builder.errors)
    return replace(mission, path=path, source=text), list(builder.errors)


def parse_value(text: str, where: str) -> ast.Value:
    """Parse the VALUE of ``--set NAME=VALUE`` (``0.7``, ``80deg``, ``stop``, ``10s..12s``)."""
    if len(text) > MAX_LINE or "\n" in text or "\r" in text:
        raise FctlError(f"{where}: a value is one line of at most {MAX_LINE} characters")
    tree = _parse_collecting(text, where, "override_value")
    grammar = _grammar()
    builder = TreeBuilder(where, text, grammar.value_keywords, grammar.event_rules, range_checked=False)
    value = builder.transform(tree)
    raise_errors(builder.errors)
    return value


def read_mission(path: Path) -> str:
    """The text of a mission file; located errors for unreadable, huge or non-UTF-8 files."""
    where = str(path)
    from fctl.yaml_load import read_regular

    try:
        raw = read_regular(path, MAX_BYTES)
    except OSError as err:
        raise PathError(where, f"cannot read the mission: {err.strerror or err}") from None
    if len(raw) > MAX_BYTES:
        raise SourceError(f"the file is larger than {MAX_BYTES} bytes", Span(where, 1, 1))
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line_start = raw.rfind(b"\n", 0, err.start) + 1
        line_end = raw.find(b"\n", err.start)
        line_bytes = raw[line_start : line_end if line_end >= 0 else len(raw)]
        column = len(raw[line_start : err.start].decode("utf-8", "replace")) + 1
        line = raw.count(b"\n", 0, err.start) + 1
        raise SourceError(
            f"not UTF-8 text: byte 0x{raw[err.start]:02x} cannot be decoded",
            Span(where, line, column),
            hint="save the file as UTF-8",
            source_line=line_bytes.decode("utf-8", "replace"),
        ) from None


def raise_errors(errors: Sequence[FctlError]) -> None:
    """Raise nothing, the one error, or an ErrorGroup of all of them."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise ErrorGroup(errors)


# ---- syntax errors --------------------------------------------------------------------------


def _check_size(text: str, path: str) -> None:
    if len(text) > MAX_BYTES:
        raise SourceError(f"the mission is longer than {MAX_BYTES} characters", Span(path, 1, 1))
    errors: list[FctlError] = []
    for number, line in enumerate(text.split("\n"), start=1):
        if len(line) > MAX_LINE:
            errors.append(
                SourceError(
                    f"line is longer than {MAX_LINE} characters",
                    Span(path, number, MAX_LINE + 1),
                    hint="split the statement or shorten it",
                    source_line=line[: MAX_LINE + 20],
                )
            )
            if len(errors) >= MAX_ERRORS:
                break
    raise_errors(errors)


def _parse_collecting(text: str, path: str, start: str) -> Tree[Token]:
    """Parse; on a syntax error, parse each statement alone to report every broken one."""
    grammar = _grammar()
    try:
        tree = grammar.lark.parse(text, start=start)
    except UnexpectedInput as first:
        errors: list[FctlError] = []
        if start == "start":
            for offset, chunk in _statements(text):
                try:
                    grammar.lark.parse(chunk, start=start)
                except UnexpectedInput as err:
                    errors.append(_syntax_error(err, chunk, path, offset))
                    if len(errors) >= MAX_ERRORS:
                        break
        # A chain of statements may fail where none fails alone; then report the first error.
        raise_errors(errors or [_syntax_error(first, text, path, 0)])
        raise AssertionError("unreachable") from None  # raise_errors raised
    depth_error = _depth_error(tree, path, text.split("\n"))
    if depth_error is not None:
        raise depth_error
    return tree


def _statements(text: str) -> list[tuple[int, str]]:
    """(lines before it, text) of each statement: a line and the ``then`` lines that go on it."""
    chunks: list[tuple[int, list[str]]] = []
    for i, line in enumerate(text.split("\n")):
        stripped = line.strip()
        opens = bool(stripped) and not stripped.startswith("#") and not _CONTINUES.match(stripped)
        if opens or (not chunks and _CONTINUES.match(stripped)):
            chunks.append((i, [line]))
        elif chunks:
            chunks[-1][1].append(line)
    return [(offset, "\n".join(lines)) for offset, lines in chunks]


def _signature(err: UnexpectedInput) -> tuple[Any, ...]:
    # The LALR state number, not lark's ParserState: that one also compares the stack depth,
    # which differs between the first statement of a file and the tenth.
    state = getattr(err.state, "position", err.state)
    if isinstance(err, UnexpectedToken):
        return ("token", state, None, err.token.type, str(err.token))
    if isinstance(err, UnexpectedCharacters):
        return ("char", state, None, None, err.char)
    return ("other", state, None, None, None)


def _expected(err: UnexpectedInput) -> set[str]:
    """The terminals the parser could take where it stopped.

    Read from the parse table: when the contextual lexer fails first, lark's ``expected`` holds
    what that lexer state knew, not what the parser wanted.
    """
    state = getattr(err, "state", None)
    position = getattr(state, "position", None)
    parse_conf = getattr(state, "parse_conf", None)
    if position is not None and parse_conf is not None:
        return set(parse_conf.parse_table.states[position].keys())
    return set(getattr(err, "expected", None) or ())


def _match_example(err: UnexpectedInput) -> str | None:
    """The message of the example that fails most like ``err``: same token, type, or state."""
    sig = _signature(err)
    by_type = by_state = None
    for message, signatures in _grammar().examples:
        for other in signatures:
            if other[:3] != sig[:3]:
                continue
            if other[3:] == sig[3:]:
                return message
            if by_type is None and other[3] == sig[3]:
                by_type = message
            if by_state is None:
                by_state = message
    return by_type or by_state


def _syntax_error(err: UnexpectedInput, text: str, path: str, offset: int) -> SourceError:
    """The SourceError that explains ``err`` in ``text``, which starts after ``offset`` lines."""
    lines = text.split("\n")
    line, column = err.line, err.column
    token: Token | None = None
    if isinstance(err, UnexpectedToken):
        token = err.token
        if token.type == "$END" or line is None or line < 1:
            # The end of the text: point just past the last thing written.
            line, column = _end_position(lines)
        elif token.type == "_THEN" and "_THEN" not in _expected(err):
            # LALR shares the state after a number between contexts, so the lexer may read a
            # continuation line where no chain can go on: blame the word 'then' itself.
            line, column = token.end_line or line, (token.end_column or 5) - 4
            message = "'then' continues a phase chain, but the line before it is not a phase"
            source_line = lines[line - 1] if line <= len(lines) else None
            return SourceError(message, Span(path, offset + line, column), source_line=source_line)
        elif token.type in ("_NL", "_THEN") and "\n" in str(token):
            # A newline token starts at the end of the broken line.
            column = len(lines[line - 1]) + 1 if line <= len(lines) else 1
    line = max(int(line or 1), 1)
    column = max(int(column or 1), 1)
    line_text = lines[line - 1] if line <= len(lines) else ""
    if token is not None and _expected(err) <= {"EQUAL"}:
        # At the end of the text lark places the token at the last word, not after it.
        end = len(text) if token.type == "$END" else token.start_pos
        slip = _misspelt_keyword(re.sub(r"\s*#[^\"\n]*$", "", text[:end]))
        if slip is not None:
            word, slip_hint, position = slip
            at_line = text.count("\n", 0, position) + 1
            at_column = position - (text.rfind("\n", 0, position) + 1) + 1
            return SourceError(
                f"unexpected word {word!r}",
                Span(path, offset + at_line, at_column),
                hint=slip_hint,
                source_line=lines[at_line - 1],
            )
    message, hint, column = _explain(err, token, line_text, column)
    return SourceError(message, Span(path, offset + line, column), hint=hint, source_line=line_text)


def _misspelt_keyword(before: str) -> tuple[str, str, int] | None:
    """(word, "did you mean ...", its offset) when the word the parser took for a parameter
    name, the last of ``before``, is a slip of a keyword that could stand there.

    ``serial untill obstacle`` reads ``untill`` as a parameter and fails at ``obstacle``
    (no '='); the keywords the parser would have taken in the word's place (``until``, ``for``,
    ``dwell``...) come from the parse table, by feeding it the text before the word.
    """
    found = re.search(r"([A-Za-z_][A-Za-z0-9_]*)\s*$", before)
    if found is None:
        return None
    grammar = _grammar()
    word = found.group(1)
    if word in grammar.keywords:
        return None
    try:
        parser = grammar.lark.parse_interactive(before[: found.start(1)], start="start")
        parser.exhaust_lexer()
        accepts = parser.accepts()
    except UnexpectedInput:
        return None
    keywords = [
        grammar.terminal_text[t].strip("'")
        for t in accepts
        if grammar.terminal_text.get(t, "").startswith("'")
    ]
    hint = suggest(word, [k for k in keywords if _NAME.fullmatch(k)])
    return None if hint is None else (word, hint, found.start(1))


def _end_position(lines: list[str]) -> tuple[int, int]:
    i = len(lines) - 1
    while i > 0 and not lines[i].strip():
        i -= 1
    content = re.sub(r"\s*#.*$", "", lines[i]) if lines else ""
    return i + 1, len(content.rstrip()) + 1


def _explain(
    err: UnexpectedInput, token: Token | None, line_text: str, column: int
) -> tuple[str, str | None, int]:
    """(message, hint, column) for a syntax error."""
    grammar = _grammar()
    first = re.match(r"\s*([A-Za-z_][A-Za-z0-9_]*)", line_text)
    first_word = first.group(1) if first else ""
    first_column = first.start(1) + 1 if first else 1
    expected = _expected(err)
    wants_arrow = any(grammar.terminal_text.get(t) == "'->'" for t in expected)
    if first_word == "then" and wants_arrow:
        # 'then' reached the parser as a plain word: no phase chain could go on here.
        return (
            "'then' continues a phase chain, but the line before it is not a phase",
            None,
            first_column,
        )
    if isinstance(err, UnexpectedCharacters):
        char = err.char
        shown = repr(char)
        if char == ";":
            return ("statements end at the end of the line; ';' is not needed", None, column)
        if ord(char) < 32 or ord(char) == 127:
            return (f"control character {shown} in the mission", "remove it", column)
        if ord(char) > 127:
            return (
                f"unexpected character {shown}",
                'names and units are ASCII; other characters may appear in "quotes" and comments',
                column,
            )
        label = _match_example(err)
        return (label or f"unexpected character {shown}", None, column)
    assert token is not None
    value = str(token)
    missing_then = _missing_then(token, expected, column)
    if missing_then is not None:
        return missing_then
    # A statement that starts with an unknown word: a misspelt keyword, most likely.
    if first_word and first_word not in grammar.keywords and first_column < column and wants_arrow:
        hint = suggest(first_word, grammar.statement_keywords)
        if hint:
            return (f"unknown statement {first_word!r}", hint, first_column)
    if token.type == "NAME":
        if value.lower() in ("nan", "inf", "infinity") and "QUANTITY" in expected:
            return (f"{value!r} is not a number a mission can use", "write a finite number", column)
        keywords = [
            grammar.terminal_text[t].strip("'")
            for t in expected
            if grammar.terminal_text.get(t, "").startswith("'")
        ]
        # A keyword out of place is not a misspelling of another one.
        if value not in grammar.keywords:
            hint = suggest(value, [k for k in keywords if _NAME.fullmatch(k)])
            if hint:
                return (f"unexpected word {value!r}", hint, column)
        if value in UNITS and _follows_number(line_text, column):
            return _unit_apart(value, column)
    previous = re.search(r"([A-Za-z_][A-Za-z0-9_]*)\s*$", line_text[: column - 1])
    if previous and expected <= {"EQUAL"} and previous.group(1) in UNITS:
        if _follows_number(line_text, previous.start(1) + 1):
            return _unit_apart(previous.group(1), previous.start(1) + 1)
    is_law = previous is not None and previous.group(1) in _law_names()
    if previous and (previous.group(1) in grammar.keywords or is_law) and expected <= {"EQUAL"}:
        # A keyword or a law was read as a parameter name: it stands after a complete statement.
        where = previous.start(1) + 1
        if first_word == "blend" and is_law:
            if re.search(r"\bof\b", line_text[: where - 1]):
                return ("the terms of a blend are separated by commas", None, where)
            return (BLEND_SYNTAX, None, where)
        return (
            "statements end at the end of the line; start the next one on a new line",
            None,
            where,
        )
    label = _match_example(err)
    if label:
        return (label, None, column)
    wanted = sorted({grammar.terminal_text.get(t, t) for t in expected})
    shown = "end of the line" if token.type in ("_NL", "$END") else repr(value)
    if len(wanted) > 8:
        wanted = wanted[:8] + ["..."]
    return (f"unexpected {shown}; expected {', '.join(wanted)}", None, column)


def _missing_then(token: Token, expected: set[str], column: int) -> tuple[str, str, int] | None:
    """A behaviour right after a phase's exit (``parallel for 25s serial``): the ``then`` that
    starts the next phase is missing. Without this the parser's state reads as a second exit."""
    word = str(token)
    if token.type != "NAME" or "_THEN" not in expected:
        return None
    if word != "blend" and word not in _law_names():
        return None
    return (
        f"a phase ends at its exit: 'then' is missing before {word!r}",
        f"start the next phase with 'then {word} ...'",
        column,
    )


def _law_names() -> list[str]:
    from fctl.registry.laws import law_names

    return law_names()


def _unit_apart(unit: str, column: int) -> tuple[str, str, int]:
    message = f"a unit is written right after its number, without a space: {unit!r}"
    return (message, f"write e.g. 0.5{unit}", column)


def _follows_number(line_text: str, column: int) -> bool:
    before = line_text[: column - 1].rstrip()
    return bool(re.search(r"\d$", before))


def _depth_error(tree: Tree[Token], path: str, lines: list[str]) -> SourceError | None:
    stack: list[tuple[Any, int]] = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if not isinstance(node, Tree):
            continue
        if depth > MAX_DEPTH:
            meta = node.meta
            line = getattr(meta, "line", 1)
            column = getattr(meta, "column", 1)
            return SourceError(
                f"nested deeper than {MAX_DEPTH} levels",
                Span(path, line, column),
                hint="split the guard into simpler ones",
                source_line=lines[line - 1] if line <= len(lines) else None,
            )
        stack.extend((child, depth + 1) for child in node.children)
    return None
