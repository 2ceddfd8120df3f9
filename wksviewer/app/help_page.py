"""Help → What the views show (a page on each view and dock) and Help → About (the version and
the paper's reference)."""

from __future__ import annotations

from html import escape

from qtpy.QtCore import Qt
from qtpy.QtWidgets import QDialog, QDialogButtonBox, QMessageBox, QTextBrowser, QVBoxLayout

from .. import __version__

__all__ = ["PAPER_REFERENCE", "HELP_SECTIONS", "help_html", "about_html", "HelpDialog",
           "show_help", "show_about"]

#: The paper the viewer is about.
PAPER_REFERENCE = ("M. Aubry, U. Schlickewei and D. Cremers. The Wave Kernel Signature: a "
                   "quantum mechanical approach to shape analysis. In IEEE International "
                   "Conference on Computer Vision Workshops (ICCV Workshops, 4D Modeling and "
                   "Tracking), pages 1626–1633, 2011.")

#: (title, what it shows) for each view, in the order of the window.
HELP_SECTIONS = (
    ("The two viewports (A and B)",
     "The two meshes, A on the left and B on the right. A left click without dragging picks "
     "the nearest vertex; a drag rotates, the wheel or a right drag zooms, a middle drag (or "
     "Shift + left drag) pans; View → Link cameras turns A and B together. After a pick both "
     "meshes are colored by the feature distance of every vertex from the picked one "
     "(eq. (11) for the WKS, the L2 distance for the HKS): blue near, red far, on the scale "
     "the color bar names (log or linear). Lines go from the pick to its k best matches on "
     "the other mesh, colored by their distance; the magenta marker is the pick, the white "
     "one its best match, the green one its true correspondent when the correspondence is "
     "known (vertex order, a ground-truth file, or a perturbed copy's own)."),
    ("Steer",
     "What the descriptors and the picture depend on: the descriptor (WKS; HKS; scaled HKS), "
     "the band of energies (log E; for the HKS, times log t) that eq. (11) sums over, σ as a "
     "multiple of the energy step δ (the paper: 7), k (the number of best matches drawn), the "
     "color scale and colormap, N (the number of eigenpairs; a larger N computes more in the "
     "background) and whether vertex i of A is vertex i of B. View → Reset to the paper's "
     "parameters sets WKS, N = 300, M = 100, σ = 7 δ and the whole band."),
    ("Pick",
     "The picked vertex and its position, its best match on the other mesh and their "
     "distance, the true correspondent and its rank among all vertices of the other mesh "
     "(rank 1 = the best match), the descriptor's grid and both spectra. The row at the top "
     "picks a vertex by its index on A or B; Copy puts the text on the clipboard."),
    ("Match",
     "The greedy matching of the paper's Sec. 3.4: feature points on A, matched to B by "
     "their descriptors, drawn as lines between the meshes (Fig. 7). With a known "
     "correspondence each line is judged by its geodesic error (green within 0.05·√area, "
     "orange within 0.15·√area, red beyond); pairs whose vertex of A has no known "
     "counterpart (a hole, say) are drawn plain blue and counted as not judged."),
    ("Perturb",
     "Makes B from A with one of the SHREC 2010 transformations (noise, holes, topology, "
     "sampling, scale, …) at strength 1–5, with its ground truth: the pick's true "
     "correspondent and rank, and the hit rate within the best 1 %, show how well the "
     "descriptor survives. The strength box's arrows step the strength; Make B from A "
     "makes it; Compare 1–5 makes all five and tabulates them."),
    ("Data set",
     "The meshes of a folder or of a `wksviewer batch` output: vertices, whether the "
     "spectrum for the current N is cached, the batch's status. Open a pair, or one mesh as A "
     "or B."),
    ("Signature (the paper's Fig. 4)",
     "The descriptor of the picked vertex as a curve over log energy (for the HKS over "
     "log t), beside its best match's and its true correspondent's, with the band of eq. (11) "
     "shaded. Where the curves agree, the vertices look alike to the descriptor."),
    ("Fields (the paper's Fig. 2)",
     "Both meshes colored by WKS(·, e) for one energy e on the slider: where a quantum "
     "particle of that energy is likely to be measured. Low energies show the big parts, high "
     "ones fine detail. Or an eigenfunction φ_k of the Laplacian (its sign, and within a "
     "repeated eigenvalue its basis, are arbitrary)."),
    ("Spectrum (the paper's Fig. 3)",
     "The eigenvalues of both meshes on a log scale, and the band-pass filters the WKS puts on "
     "them at the current σ beside the low-pass filters of the HKS: why the WKS separates "
     "scales that the HKS mixes."),
    ("Paper (Help → Reproduce the paper's figures…)",
     "The paper's figures made by `wksviewer paper`'s code on the bundled demo (and a data "
     "folder, if given), into a folder with an index.html that sets our numbers beside the "
     "paper's; Show live opens a figure's view here: its meshes in A and B, its parameters, "
     "its pick, and the docks that show it in front."),
    ("Files",
     "File → Save session… keeps the meshes (where they come from), the parameters, the pick "
     "and the cameras in a small JSON file that File → Open session… or `wksviewer "
     "session.json` opens. A correspondence file has one line per vertex of B: the vertex of A "
     "it corresponds to (from 0), or −1 for none."),
)


def help_html() -> str:
    """The Help page as rich text."""
    parts = [f"<h2>What the views show</h2><p>wksviewer {escape(__version__)}: the Wave Kernel "
             "Signature of the paper below, on two meshes. Each dock can be moved, floated or "
             "closed; the View menu shows a closed one again and restores the default "
             "layout.</p>"]
    for title, text in HELP_SECTIONS:
        parts.append(f"<h3>{escape(title)}</h3><p>{escape(text)}</p>")
    parts.append(f"<p><i>{escape(PAPER_REFERENCE)}</i></p>")
    return "".join(parts)


def about_html() -> str:
    """Help → About: the version, what the viewer is, and the paper's reference."""
    return (f"<h3>wksviewer {escape(__version__)}</h3>"
            "<p>See and touch the Wave Kernel Signature: click a vertex to see its feature "
            "distance to every vertex of both meshes (the paper's Fig. 5) and lines to its "
            "best matches (Fig. 6).</p>"
            f"<p>The paper:<br><i>{escape(PAPER_REFERENCE)}</i></p>"
            "<p>Help → What the views show explains each view.</p>")


class HelpDialog(QDialog):
    """The Help page, a non-modal window beside the viewer."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setWindowTitle("wksviewer: what the views show")
        self.browser = QTextBrowser(self)
        self.browser.setOpenExternalLinks(True)
        self.browser.setHtml(help_html())
        buttons = QDialogButtonBox(QDialogButtonBox.Close, self)
        buttons.rejected.connect(self.close)
        layout = QVBoxLayout(self)
        layout.addWidget(self.browser)
        layout.addWidget(buttons)
        self.resize(640, 720)


def show_help(window) -> HelpDialog:
    """Show the Help page (one per window, raised if already open)."""
    dialog = getattr(window, "help_dialog", None)
    if dialog is None:
        dialog = window.help_dialog = HelpDialog(window)
    dialog.show()
    dialog.raise_()
    return dialog


def show_about(window) -> QMessageBox:
    box = QMessageBox(QMessageBox.Information, "About wksviewer", about_html(),
                      QMessageBox.Ok, window)
    box.setTextFormat(Qt.RichText)
    box.open()  # not modal: the window keeps working (and tests need not close it)
    window.about_dialog = box
    return box
