"""What the PDF (``make pdf``, the LaTeX builder) does differently from the
HTML book.

- **Solutions at the end of each chapter.** In the HTML book a solution is a
  folded dropdown under its exercise; on paper it would sit in plain view
  under the question. Every solution of a chapter (a notebook or a page)
  moves, in order, to a section "Solutions" at the chapter's end; its title
  still names and links its exercise.

- **One bibliography.** Each notebook's page lists the works it cites at its
  end, and the landing page lists them all; in one document that would
  print every work several times. The PDF keeps one copy of each entry, in
  the one bibliography LaTeX prints at the end, and drops the lists' own
  sections (their entries are all there). A citation links to its own
  page's copy of the entry (``\\hyperlink{cite.PAGE:ID}``, from
  sphinxcontrib-bibtex), so the kept entry carries the anchor of each copy
  it replaces: every citation still lands on its entry.

Only the LaTeX builder runs these (post-transforms on the assembled
document), so the HTML book and the doctrees it caches are untouched.
"""
from docutils import nodes
from sphinx import addnodes
from sphinx.transforms.post_transforms import SphinxPostTransform

SOLUTIONS_TITLE = "Solutions"


def repair_parents(node):
    """Set every node's parent from the tree itself. Jupyter Book's LaTeX
    post-transform (sphinx-jupyterbook-latex, priority 700) moves children
    into new nodes without updating their ``parent``, so a walk up from a
    node can leave the tree; a walk down cannot."""
    for child in node.children:
        child.parent = node
        if isinstance(child, nodes.Element):
            repair_parents(child)


def chapter_of(node):
    """The start_of_file (one document of the book) a node belongs to."""
    while node is not None and not isinstance(node, addnodes.start_of_file):
        node = node.parent
    return node


class SolutionsAtTheEnd(SphinxPostTransform):
    default_priority = 760          # after sphinx-jupyterbook-latex's restructuring
    builders = ("latex",)

    def run(self, **kwargs):
        from sphinx_exercise.nodes import solution_node

        repair_parents(self.document)
        for chapter in list(self.document.findall(addnodes.start_of_file)):
            solutions = [node for node in chapter.findall(solution_node)
                         if chapter_of(node) is chapter]
            if not solutions:
                continue
            home = next((child for child in chapter.children
                         if isinstance(child, nodes.section)), chapter)
            section = nodes.section(ids=[f"solutions-{chapter['docname']}".replace("/", "-")])
            section += nodes.title(text=SOLUTIONS_TITLE)
            for solution in solutions:
                solution.parent.remove(solution)
                section += solution
            home += section


class OneBibliography(SphinxPostTransform):
    # After sphinx-jupyterbook-latex's restructuring (700), before Sphinx
    # gathers every citation into the bibliography at the end (750).
    default_priority = 745
    builders = ("latex",)

    def run(self, **kwargs):
        repair_parents(self.document)
        kept, lists = {}, []
        for citation in list(self.document.findall(nodes.citation)):
            if citation.parent not in lists:
                lists.append(citation.parent)     # a page's list (a container)
            label = citation[0].astext()
            if label not in kept:
                kept[label] = citation
            else:
                # The anchor LaTeX's \bibitem would have made for this copy.
                anchor = rf"\hypertarget{{cite.{citation['docname']}:{citation['ids'][0]}}}{{}}"
                kept[label][-1] += nodes.raw("", anchor, format="latex")
        for found in lists:
            self._drop_list(found)
        for citation in kept.values():
            self.document += citation

    @staticmethod
    def _drop_list(found):
        """A page's reference list goes, with its heading: a section of its
        own, or, on the landing page (whose sections sphinx-jupyterbook-latex
        flattened), the heading and the sentence before it."""
        parent = found.parent
        if isinstance(parent, nodes.section) and all(
                child is found or isinstance(child, nodes.title) for child in parent.children):
            parent.parent.remove(parent)
            return
        index = parent.index(found)
        parent.remove(found)
        before = parent.children[max(0, index - 2):index]
        if (len(before) == 2 and isinstance(before[1], nodes.paragraph)
                and type(before[0]).__name__ == "RootHeader"):
            parent.remove(before[1])
            parent.remove(before[0])


def setup(app):
    app.add_post_transform(SolutionsAtTheEnd)
    app.add_post_transform(OneBibliography)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
