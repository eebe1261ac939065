#!/usr/bin/env python3
"""List every function in src/lib/**/*.cpp and include/**/*.hpp longer than --max lines.

A function's length runs from the first line of its declaration (template header and
return type included) to the line of its closing brace. Free functions, member functions
defined in or outside their class, constructors with initialiser lists and lambdas bound to a
namespace-scope variable are functions; a lambda inside a function counts towards the
function that encloses it. Namespace, class, struct, union and enum bodies are not
functions: the functions inside them are measured one by one.

The scanner is a small C++ lexer, not a compiler: comments, string literals (raw strings
included), character literals, digit separators and preprocessor lines are skipped before
braces are matched, so a brace in any of them cannot mislead it.

Usage: tools/check-function-length.py [--max N] [--root DIR] [PATH ...]
Prints "file:line name length" for every function over the limit (longest first) and exits 1
if there is any, 0 if none, 2 on a file it cannot read or balance.
"""

from __future__ import annotations

import argparse
import pathlib
import re
import sys
from dataclasses import dataclass

DEFAULT_MAX = 100
DEFAULT_GLOBS = ("src/lib/**/*.cpp", "include/**/*.hpp")


@dataclass
class Token:
    kind: str  # "id", "num", "str", "punct"
    text: str
    line: int


class ScanError(Exception):
    pass


_RAW_PREFIXES = {"R", "LR", "uR", "UR", "u8R"}
_CHAR_PREFIXES = {"L", "u", "U", "u8"}
_PUNCT3 = {"<<=", ">>=", "...", "->*", "<=>"}
_PUNCT2 = {
    "::", "->", "++", "--", "<<", ">>", "<=", ">=", "==", "!=", "&&", "||", "+=", "-=",
    "*=", "/=", "%=", "&=", "|=", "^=", ".*", "##",
}


def skip_block_comment(text: str, i: int, line: int) -> tuple[int, int]:
    """Past the /* ... */ that starts at text[i]: the index after it and the line it ends on."""
    end = text.find("*/", i + 2)
    if end < 0:
        raise ScanError(f"line {line}: unterminated comment")
    return end + 2, line + text.count("\n", i, end)


def tokenize(text: str) -> list[Token]:
    """Split C++ source into tokens, dropping comments and preprocessor directives."""
    tokens: list[Token] = []
    i, n, line = 0, len(text), 1
    at_line_start = True
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
            at_line_start = True
            continue
        if c in " \t\r\f\v":
            i += 1
            continue
        if c == "\\" and i + 1 < n and text[i + 1] == "\n":
            i += 2
            line += 1
            continue
        if at_line_start and c == "#":
            # Preprocessor directive: skip to the end of the line, honouring continuations
            # and comments (a /* */ may span lines).
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    i += 2
                    line += 1
                    continue
                if text.startswith("/*", i):
                    i, line = skip_block_comment(text, i, line)
                    continue
                if text.startswith("//", i):
                    while i < n and text[i] != "\n":
                        i += 1
                    break
                i += 1
            continue
        at_line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                i += 1
            continue
        if text.startswith("/*", i):
            i, line = skip_block_comment(text, i, line)
            continue
        if c.isalpha() or c == "_":
            j = i
            while j < n and (text[j].isalnum() or text[j] == "_"):
                j += 1
            word = text[i:j]
            if j < n and text[j] == '"' and word in _RAW_PREFIXES:
                i, line = _skip_raw_string(text, j, line)
                tokens.append(Token("str", "R\"\"", line))
                continue
            if j < n and text[j] in "'\"" and word in _CHAR_PREFIXES:
                i, line = _skip_quoted(text, j, line)
                tokens.append(Token("str", "\"\"", line))
                continue
            tokens.append(Token("id", word, line))
            i = j
            continue
        if c.isdigit() or (c == "." and i + 1 < n and text[i + 1].isdigit()):
            j = i + 1
            while j < n:
                d = text[j]
                if d.isalnum() or d in "_.":
                    j += 1
                elif d == "'" and j + 1 < n and text[j + 1].isalnum():
                    j += 1  # digit separator, 1'000'000
                elif d in "+-" and text[j - 1] in "eEpP" and not text[i:j].startswith(("0x", "0X")):
                    j += 1
                elif d in "+-" and text[j - 1] in "pP":
                    j += 1
                else:
                    break
            tokens.append(Token("num", text[i:j], line))
            i = j
            continue
        if c in "'\"":
            start_line = line
            i, line = _skip_quoted(text, i, line)
            tokens.append(Token("str", "\"\"", start_line))
            continue
        if text[i : i + 3] in _PUNCT3:
            tokens.append(Token("punct", text[i : i + 3], line))
            i += 3
            continue
        if text[i : i + 2] in _PUNCT2:
            tokens.append(Token("punct", text[i : i + 2], line))
            i += 2
            continue
        tokens.append(Token("punct", c, line))
        i += 1
    return tokens


def _skip_quoted(text: str, i: int, line: int) -> tuple[int, int]:
    quote = text[i]
    j = i + 1
    n = len(text)
    while j < n:
        d = text[j]
        if d == "\\":
            if j + 1 < n and text[j + 1] == "\n":
                line += 1
            j += 2
            continue
        if d == "\n":
            raise ScanError(f"line {line}: unterminated {quote}-literal")
        if d == quote:
            return j + 1, line
        j += 1
    raise ScanError(f"line {line}: unterminated {quote}-literal")


def _skip_raw_string(text: str, i: int, line: int) -> tuple[int, int]:
    # text[i] == '"'; R"delim( ... )delim"
    open_paren = text.find("(", i + 1)
    if open_paren < 0 or open_paren - i - 1 > 16:
        raise ScanError(f"line {line}: malformed raw string")
    delim = text[i + 1 : open_paren]
    close = text.find(")" + delim + '"', open_paren + 1)
    if close < 0:
        raise ScanError(f"line {line}: unterminated raw string")
    end = close + len(delim) + 2
    return end, line + text.count("\n", i, end)


@dataclass
class Function:
    name: str
    line: int
    end_line: int

    @property
    def length(self) -> int:
        return self.end_line - self.line + 1


_CLASS_KEYS = {"class", "struct", "union", "enum"}
_ACCESS = {"public", "private", "protected"}
_NOT_NAMES = {
    "decltype", "alignas", "__attribute__", "noexcept", "requires", "sizeof", "alignof",
    "static_assert", "__declspec", "explicit",
}


def _match_brace(tokens: list[Token], i: int) -> int:
    """Index of the '}' matching tokens[i] == '{'."""
    depth = 0
    for j in range(i, len(tokens)):
        t = tokens[j].text
        if t == "{":
            depth += 1
        elif t == "}":
            depth -= 1
            if depth == 0:
                return j
    raise ScanError(f"line {tokens[i].line}: unbalanced '{{'")


def _function_name(head: list[Token]) -> str | None:
    """Name of the function a declaration head declares, or None if it is no function."""
    depth = 0
    for k, t in enumerate(head):
        if t.text == "=" and depth == 0:
            # A variable initialised by a lambda: `auto f = [](...) {`.
            rest = head[k + 1 :]
            if rest and rest[0].text == "[" and k > 0 and head[k - 1].kind == "id":
                return head[k - 1].text + " (lambda)"
            return None
        if t.text == "(":
            if depth == 0 and k > 0:
                prev = head[k - 1]
                name = _qualified_name_ending_at(head, k - 1)
                if name is not None and prev.text not in _NOT_NAMES:
                    return name
            depth += 1
        elif t.text == ")":
            depth -= 1
    return None


def _qualified_name_ending_at(head: list[Token], k: int) -> str | None:
    """The (qualified) name whose last token is head[k], e.g. Foo::bar or operator==."""
    # operator overloads: operator followed by symbol tokens, or operator() / operator[].
    for back in range(k, max(-1, k - 4), -1):
        if head[back].text == "operator":
            if back == k and head[k].kind == "id":
                break
            parts = [head[back].text] + [t.text for t in head[back + 1 : k + 1]]
            start = back
            name = "".join(parts)
            return _prefix_qualifiers(head, start) + name
    if head[k].kind != "id":
        if head[k].text == ")" and k >= 2 and head[k - 1].text == "(" and head[k - 2].text == "operator":
            return _prefix_qualifiers(head, k - 2) + "operator()"
        return None
    name = head[k].text
    if k >= 1 and head[k - 1].text == "~":
        name = "~" + name
        k -= 1
    return _prefix_qualifiers(head, k) + name


def _prefix_qualifiers(head: list[Token], start: int) -> str:
    prefix = ""
    k = start
    while k >= 2 and head[k - 1].text == "::" and head[k - 2].kind == "id":
        prefix = head[k - 2].text + "::" + prefix
        k -= 2
    return prefix


def find_functions(tokens: list[Token]) -> list[Function]:
    functions: list[Function] = []
    _scan_scope(tokens, 0, len(tokens), functions)
    return functions


def _scan_scope(tokens: list[Token], i: int, end: int, out: list[Function]) -> None:
    """Scan a namespace or class body tokens[i:end] for function definitions."""
    head: list[Token] = []
    paren = 0
    while i < end:
        t = tokens[i]
        if t.text in ("(", "["):
            paren += 1
        elif t.text in (")", "]"):
            paren -= 1
        if t.text == ";" and paren == 0:
            head = []
            i += 1
            continue
        if t.text == "}":
            raise ScanError(f"line {t.line}: unbalanced '}}'")
        if (
            t.text == ":"
            and paren == 0
            and len(head) == 1
            and head[0].text in _ACCESS
        ):
            head = []
            i += 1
            continue
        if t.text != "{":
            head.append(t)
            i += 1
            continue
        close = _match_brace(tokens, i)
        if paren > 0:
            # A brace inside parentheses (default argument, initialiser expression).
            head.extend(tokens[i : close + 1])
            i = close + 1
            continue
        kind = _classify(head, tokens[i - 1] if i > 0 else None)
        if kind == "init":
            # A brace initialiser in a constructor's member-initialiser list, or of a
            # variable: part of the head, not a body.
            head.extend(tokens[i : close + 1])
            i = close + 1
            continue
        if kind == "scope":
            _scan_scope(tokens, i + 1, close, out)
        elif kind == "function":
            name = _function_name(head) or "?"
            out.append(Function(name, head[0].line, tokens[close].line))
        # Whatever follows a class body or an initialiser (`struct X {...} x;`,
        # `auto v = T{...};`) up to ';' is dropped with the head there.
        head = []
        i = close + 1


def _classify(head: list[Token], before: Token | None) -> str:
    """What the '{' after `head` opens: scope, function, init or other."""
    if not head:
        return "other"
    texts = [t.text for t in head]
    if "namespace" in texts or (texts[0] == "extern" and len(texts) <= 2):
        return "scope"
    # class/struct/union/enum head: the keyword comes before any '(' or '='.
    for t in texts:
        if t in ("(", "="):
            break
        if t in _CLASS_KEYS:
            return "scope"
    name = _function_name(head)
    if name is None:
        return "other"
    if name.endswith(" (lambda)"):
        return "function"
    # Inside a constructor's member-initialiser list `) : a_(x), b_{y} {`, a brace right
    # after a name (or a template argument list) initialises a member; the body's brace
    # follows ')' or '}'.
    if _in_member_init_list(head) and before is not None:
        if before.kind == "id" or before.text == ">":
            return "init"
    return "function"


def _in_member_init_list(head: list[Token]) -> bool:
    depth = 0
    for k, t in enumerate(head):
        if t.text in ("(", "[", "{"):
            depth += 1
        elif t.text in (")", "]", "}"):
            depth -= 1
        elif t.text == ":" and depth == 0 and k > 0 and head[k - 1].text == ")":
            return True
    return False


def default_files(root: pathlib.Path) -> list[pathlib.Path]:
    files: set[pathlib.Path] = set()
    for pattern in DEFAULT_GLOBS:
        files.update(p for p in root.glob(pattern) if p.is_file())
    return sorted(files)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--max", type=int, default=DEFAULT_MAX, metavar="N",
                        help=f"longest allowed function in lines (default {DEFAULT_MAX})")
    parser.add_argument("--root", type=pathlib.Path,
                        default=pathlib.Path(__file__).resolve().parent.parent,
                        help="repository root (default: this script's repository)")
    parser.add_argument("paths", nargs="*", type=pathlib.Path,
                        help="files to check instead of src/lib/**/*.cpp and include/**/*.hpp")
    args = parser.parse_args(argv)
    if args.max < 1:
        parser.error("--max must be at least 1")

    files = [p if p.is_absolute() else pathlib.Path.cwd() / p for p in args.paths] \
        if args.paths else default_files(args.root)
    long_ones: list[tuple[int, str, str]] = []
    failed = False
    for path in files:
        try:
            text = path.read_text(encoding="utf-8")
            functions = find_functions(tokenize(text))
        except (OSError, UnicodeDecodeError, ScanError) as e:
            print(f"{path}: cannot scan: {e}", file=sys.stderr)
            failed = True
            continue
        try:
            shown = path.resolve().relative_to(args.root.resolve())
        except ValueError:
            shown = path
        for f in functions:
            if f.length > args.max:
                long_ones.append((f.length, f"{shown}:{f.line}", f.name))
    long_ones.sort(key=lambda x: (-x[0], x[1]))
    for length, where, name in long_ones:
        print(f"{where} {name} {length}")
    if failed:
        return 2
    if long_ones:
        print(f"{len(long_ones)} function(s) over {args.max} lines", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
