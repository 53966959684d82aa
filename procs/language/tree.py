"""Parse trees with groundings at every phrase, their bracketed text form and
binarisation for the CKY parser.

Bracketed form (Penn style, groundings in braces after the label):
    (S{kitchen, kitchen(down(hallway))} (VP (VB go) (PP (TO to) (NP{kitchen} (DT the) (NN kitchen)))))
A preterminal is (TAG word). A phrase without braces has no grounding given
(the empty set when the tree is a labelled corpus tree).
"""
from dataclasses import dataclass, field

PHRASE_TYPES = ("S", "SBAR", "VP", "PP", "NP", "WHNP", "ADVP", "ADJP", "PRT", "FRAG")
BIN_PREFIX = "@"   # labels of nodes the binarisation introduced


@dataclass
class Tree:
    label: str
    children: list = field(default_factory=list)   # Tree, or a str word for a preterminal
    groundings: tuple = ()                         # symbols, sorted

    @property
    def is_preterminal(self) -> bool:
        return len(self.children) == 1 and isinstance(self.children[0], str)

    def words(self) -> list[str]:
        if self.is_preterminal:
            return [self.children[0]]
        return [w for c in self.children for w in c.words()]

    def tags(self) -> list[str]:
        if self.is_preterminal:
            return [self.label]
        return [t for c in self.children for t in c.tags()]

    def phrases(self):
        """Phrase nodes (not preterminals), children before parents."""
        for c in self.children:
            if isinstance(c, Tree) and not c.is_preterminal:
                yield from c.phrases()
        yield self

    def phrase_children(self) -> list["Tree"]:
        return [c for c in self.children if not c.is_preterminal]

    def leaf_children(self) -> list["Tree"]:
        return [c for c in self.children if c.is_preterminal]

    def spans(self, start: int = 0) -> dict[int, tuple[int, int]]:
        """id(node) -> (first word index, end) for every phrase node."""
        out, i = {}, start
        for c in self.children:
            if c.is_preterminal:
                i += 1
            else:
                out.update(c.spans(i))
                i += len(c.words())
        out[id(self)] = (start, i)
        return out

    def to_text(self, groundings: bool = True) -> str:
        if self.is_preterminal:
            return f"({self.label} {self.children[0]})"
        g = "{" + ", ".join(self.groundings) + "}" if groundings and self.groundings else ""
        return f"({self.label}{g} " + " ".join(c.to_text(groundings) for c in self.children) + ")"

    def without_groundings(self) -> "Tree":
        if self.is_preterminal:
            return Tree(self.label, list(self.children))
        return Tree(self.label, [c.without_groundings() for c in self.children])

    def __str__(self):
        return self.to_text()


class TreeSyntaxError(ValueError):
    pass


def _split_groundings(text: str) -> tuple[str, ...]:
    """'a, b(c(d)), e' -> ('a', 'b(c(d))', 'e'): split at top-level commas."""
    out, depth, cur = [], 0, []
    for ch in text:
        if ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        depth += (ch == "(") - (ch == ")")
        cur.append(ch)
    out.append("".join(cur).strip())
    return tuple(sorted(s for s in out if s))


def parse_tree(text: str) -> Tree:
    """Read the bracketed form; TreeSyntaxError says where it is wrong."""
    pos = 0
    n = len(text)

    def skip():
        nonlocal pos
        while pos < n and text[pos].isspace():
            pos += 1

    def read_node() -> Tree:
        nonlocal pos
        skip()
        if pos >= n or text[pos] != "(":
            raise TreeSyntaxError(f"expected '(' at character {pos}")
        pos += 1
        start = pos
        while pos < n and not text[pos].isspace() and text[pos] not in "(){}":
            pos += 1
        label = text[start:pos]
        if not label:
            raise TreeSyntaxError(f"missing label at character {start}")
        groundings = ()
        if pos < n and text[pos] == "{":
            end = text.find("}", pos)
            if end < 0:
                raise TreeSyntaxError(f"unclosed '{{' at character {pos}")
            groundings = _split_groundings(text[pos + 1:end])
            pos = end + 1
        skip()
        children = []
        if pos < n and text[pos] != "(":
            start = pos
            while pos < n and not text[pos].isspace() and text[pos] != ")":
                pos += 1
            children.append(text[start:pos])
            skip()
        else:
            while pos < n and text[pos] == "(":
                children.append(read_node())
                skip()
        if pos >= n or text[pos] != ")":
            raise TreeSyntaxError(f"expected ')' at character {pos} (node {label})")
        pos += 1
        if not children:
            raise TreeSyntaxError(f"node {label} at character {start} has no children")
        return Tree(label, children, groundings)

    tree = read_node()
    skip()
    if pos != n:
        raise TreeSyntaxError(f"text after the tree at character {pos}")
    return tree


def binarize(tree: Tree, sibling: bool = False) -> Tree:
    """Right-factored binarisation: (A B C D) -> (A B (@A C D)). Unary phrases
    stay unary; preterminals stay. sibling: the @ nodes also name the child
    before them, (A B (@A>B C D)) (first-order horizontal Markovisation), so
    "(VP VB NP , VP)" is not assembled from the tail of "(VP VP , VP)"."""
    if tree.is_preterminal:
        return Tree(tree.label, list(tree.children))
    kids = [binarize(c, sibling) for c in tree.children]
    label = tree.label
    while len(kids) > 2:
        inner_label = BIN_PREFIX + label.lstrip(BIN_PREFIX)
        if sibling:
            inner_label += ">" + kids[-3].label
        kids = kids[:-2] + [Tree(inner_label, kids[-2:])]
    return Tree(tree.label, kids)


def debinarize(tree: Tree) -> Tree:
    """Splice the @ nodes back into their parents."""
    if tree.is_preterminal:
        return Tree(tree.label, list(tree.children))
    kids = []
    for c in tree.children:
        d = debinarize(c)
        if d.label.startswith(BIN_PREFIX):
            kids.extend(d.children)
        else:
            kids.append(d)
    return Tree(tree.label, kids)
