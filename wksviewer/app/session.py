"""The session model — plain Python, no Qt, and the only place the viewer's state changes: the
two mesh slots (mesh, where it came from, spectrum, descriptors), the parameters, the pick and
its distances and best matches, the ground truth (a core Correspondence), the perturbed pair
the Perturb dock made, the Match dock's result, and the energy the Fields dock shows.

The window, the scene and the docks subscribe to :class:`~.events.Event` attributes of a
:class:`Session` (the napari way: the model knows nothing of its views). Data flows one way and
every change re-enters the chain at the latest step it invalidates::

    mesh ─► spectrum ─► descriptors (shared grid, σ, kind) ─► distances from the pick ─► view
            (background job)   set_parameters(variance=…)      set_parameters(band=…, n_matches=…)

:attr:`Session.counts` counts how often each step ran, so tests (and a curious user) can see
that a band change recomputed only distances.

Everything here runs on the caller's thread; the window calls it on the GUI thread. Long jobs
(loading, spectra) are not started here: the window runs them (see :mod:`.workers`) and hands
the results to :meth:`Session.set_mesh` and :meth:`Session.set_spectrum`.
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Optional

import numpy as np

from ..core import Descriptors, Mesh, Spectrum, best_matches, compute_descriptors
from ..core.descriptors import DESCRIPTOR_KINDS, DESCRIPTOR_NAMES
from ..core.correspondence import Correspondence, CorrespondenceError
from ..core.distance import rank_of
from ..core.signatures import MARGIN
from ..core.perturb import Perturbation
from .events import Event
from .sources import FileSource, MeshSource

__all__ = ["Parameters", "Pick", "Matches", "Slot", "PerturbedPair", "DescriptorRequest",
           "Session", "fast_descriptors", "SLOT_NAMES", "COLORMAPS", "PAPER_PARAMETERS"]

log = logging.getLogger(__name__)

SLOT_NAMES = ("A", "B")
#: Colormaps offered for distances; all run blue (near) to red (far) but viridis/plasma.
COLORMAPS = ("turbo", "jet", "coolwarm", "viridis", "plasma")


@dataclass(frozen=True)
class Parameters:
    """What the user steers.

    Attributes
    ----------
    kind : {"wks", "hks", "shks"}
    band : (float, float) or None
        The band of eq. (11) in axis units (log energy for the WKS, log t for the HKS);
        ``None`` is the whole grid.
    variance : float
        σ as a multiple of δ (paper: 7).
    n_matches : int
        k, the number of best matches drawn.
    log_scale : bool
        Color distances on a log scale (Fig. 5) or a linear one.
    colormap : str
    n_eigenpairs : int
        N, the number of eigenpairs the descriptors use.
    n_energies : int
        M, the number of energies (or times).
    vertex_order : bool
        The meshes correspond by vertex order (vertex i of A is vertex i of B).
    """

    kind: str = "wks"
    band: Optional[tuple[float, float]] = None
    variance: float = 7.0
    n_matches: int = 50
    log_scale: bool = True
    colormap: str = "turbo"
    n_eigenpairs: int = 300
    n_energies: int = 100
    vertex_order: bool = True

    def validated(self) -> "Parameters":
        if self.kind not in DESCRIPTOR_KINDS:
            raise ValueError(f"unknown descriptor {self.kind!r}; choose from {DESCRIPTOR_KINDS}")
        if not 1 <= self.variance <= 50:
            raise ValueError(f"σ must be between 1 and 50 times δ, got {self.variance}")
        if self.n_matches < 1:
            raise ValueError(f"k must be at least 1, got {self.n_matches}")
        if self.n_eigenpairs < 2:
            raise ValueError(f"need at least 2 eigenpairs, got {self.n_eigenpairs}")
        if self.colormap not in COLORMAPS:
            raise ValueError(f"unknown colormap {self.colormap!r}; choose from {COLORMAPS}")
        return self


#: The parameters of the paper's experiments (Sec. 4: N = 300 eigenpairs, M = 100 energies,
#: σ = 7δ) on the whole band: what "Reset to the paper's parameters" sets. The view's own
#: choices (k, color scale, colormap, vertex order) are not the paper's and are kept.
PAPER_PARAMETERS = {"kind": "wks", "band": None, "variance": 7.0, "n_eigenpairs": 300,
                    "n_energies": 100}
#: The parameters a new pair inherits that were chosen for the old one.
PAIR_PARAMETERS = ("band", "variance")


#: Which step a parameter invalidates. Anything not listed only changes the view.
_DESCRIPTOR_PARAMETERS = {"kind", "variance", "n_energies", "n_eigenpairs"}
_DISTANCE_PARAMETERS = {"band", "n_matches"}
_CORRESPONDENCE_PARAMETERS = {"vertex_order"}


@dataclass(frozen=True)
class Pick:
    """A picked vertex: ``slot`` 0 (A) or 1 (B), and its index in that mesh."""

    slot: int
    vertex: int


@dataclass(frozen=True)
class Matches:
    """The best matches of the picked vertex on the other mesh.

    Attributes
    ----------
    target : int
        The slot the matches lie on.
    indices : (k,) int64
        Vertex indices, nearest first.
    distances : (k,) float64
        Their feature distances.
    """

    target: int
    indices: np.ndarray
    distances: np.ndarray


@dataclass
class Slot:
    """One side of the session.

    Attributes
    ----------
    mesh : Mesh or None
    source : MeshSource or None
        Where the mesh came from (:mod:`.sources`; Reload reads it again).
    spectrum : Spectrum or None
        The spectrum the descriptors use (``full_spectrum`` truncated to N).
    full_spectrum : Spectrum or None
        The largest spectrum computed for this mesh; a smaller N truncates it.
    values32 : (n, M) float32 or None
        This slot's descriptors as float32, what the pick path reads.
    squared32 : (n, k) float32 or None
        φ² of ``full_spectrum``, kept so that a new σ costs one matrix product.
    """

    mesh: Optional[Mesh] = None
    source: Optional[MeshSource] = None
    spectrum: Optional[Spectrum] = None
    full_spectrum: Optional[Spectrum] = None
    values32: Optional[np.ndarray] = None
    squared32: Optional[np.ndarray] = None

    @property
    def ready(self) -> bool:
        """The slot has descriptors: it can be picked and colored."""
        return self.values32 is not None

    @property
    def path(self) -> Optional[str]:
        """The file the mesh was read from, if any."""
        return getattr(self.source, "path", None)


@dataclass(frozen=True, eq=False)
class PerturbedPair:
    """A perturbed copy in the session (the Perturb dock's lab): the mesh it was made from, the
    result, and its ground truth.

    Attributes
    ----------
    source_hash : str
        The mesh the copy was made from.
    result : Perturbation
        The copy (``result.mesh``), how it was made, and ``result.ground_truth``.
    truth : Correspondence
        ``result.ground_truth`` as the core's type (source = the original, target = the copy).
    """

    source_hash: str
    result: Perturbation
    truth: Correspondence


def fast_descriptors(slots, parameters: Parameters, grid=None) -> Descriptors:
    """The session's descriptors: :func:`~wksviewer.core.compute_descriptors` in float32 from
    each slot's cached φ² (a σ change then costs one matrix product per mesh), on ``grid``
    when given (a data set's) instead of the one the slots share."""
    p = parameters
    return compute_descriptors([s.spectrum for s in slots], p.kind, p.n_energies, p.variance,
                               dtype=np.float32, squared=[s.squared32 for s in slots],
                               grid=grid)


#: The descriptors of parameter sets computed before (σ, descriptor, N, …) for the meshes and
#: spectra as they are, kept up to this many bytes, newest last: a σ dragged back over values
#: it passed, or a switch back to the WKS, shows them at once instead of computing them again.
DESCRIPTOR_CACHE_BYTES = 256 * 2 ** 20


@dataclass(frozen=True, eq=False)
class DescriptorRequest:
    """New descriptors asked for by a parameter change: everything their computation reads,
    captured when asked (the arrays are the session's, never written into), so it can run on
    another thread.

    Attributes
    ----------
    number : int
        The request's place in line: a result older than the one shown is dropped.
    epoch : int
        The meshes and spectra it was made for: a result is dropped once they change.
    slots : tuple of int
        The slots whose descriptors these are, in order.
    inputs : tuple of Slot
        Their spectra and cached φ².
    parameters : Parameters
    grid : EnergyGrid, TimeGrid or None
        A data set's grid to compute them on, else None (the one the spectra share).
    """

    number: int
    epoch: int
    slots: tuple
    inputs: tuple
    parameters: Parameters
    grid: object = None

    def compute(self) -> Descriptors:
        return fast_descriptors(self.inputs, self.parameters, self.grid)

    @property
    def key(self) -> tuple:
        """What its descriptors depend on (see :meth:`Session._descriptor_key`)."""
        return _descriptor_key(self.epoch, self.slots, self.parameters,
                               [s.spectrum for s in self.inputs], self.grid)


def _descriptor_key(epoch, slots, parameters, spectra, grid) -> tuple:
    p = parameters
    return (epoch, tuple(slots), p.kind, p.n_energies, p.variance,
            tuple(s.k for s in spectra), id(grid))


class Session:
    """Two slots (A and B), the parameters, the pick, and what follows from them.

    Events (``session.<name>.connect(callback)``):

    ``mesh_changed(slot)``
        A mesh was put into (or removed from) a slot; its spectrum is not there yet.
    ``spectrum_changed(slot)``
        A slot got its spectrum.
    ``descriptors_changed()``
        :attr:`descriptors` and every slot's ``values32`` were recomputed (or could not be:
        :attr:`descriptors_problem` says why).
    ``parameters_changed(names: frozenset)``
        :attr:`parameters` changed; ``names`` are the fields that did.
    ``pick_changed(pick or None)``
    ``distances_changed()``
        :attr:`distances` and :attr:`matches` were recomputed (or cleared).
    ``correspondence_changed()``
    ``slots_swapped()``
    ``field_changed()``
        :attr:`field_column` changed.
    ``perturbation_changed()``
        :attr:`perturbation` changed.
    ``match_changed()``
        :attr:`match` or :attr:`match_lines_visible` changed.
    ``cache_changed()``
        The on-disk spectrum cache lost spectra (cleared, or pruned to its cap): a view that
        says which spectra are cached looks again. Nothing in the session changes.
    """

    def __init__(self, parameters: Parameters | None = None):
        self.slots = [Slot(), Slot()]
        self.parameters = (parameters or Parameters()).validated()
        self.pick: Optional[Pick] = None
        self.descriptors: Optional[Descriptors] = None
        #: slot index → position in ``descriptors.values``
        self._columns: dict[int, int] = {}
        self.distances: list[Optional[np.ndarray]] = [None, None]
        self.matches: Optional[Matches] = None
        #: The ground truth (the core's Correspondence) or None. Its targets are the vertices of
        #: the mesh in :attr:`correspondence_slot` (B as loaded, 1), its sources those of the
        #: other; :meth:`swap` moves the meshes and flips the slot instead of inverting the map,
        #: which would lose many-to-one maps.
        self.correspondence: Optional[Correspondence] = None
        self.correspondence_slot: int = 1
        self.correspondence_path: Optional[str] = None
        #: The descriptor column the Fields dock shows (the energy the Signature dock marks),
        #: or None when no energy field is shown.
        self.field_column: Optional[int] = None
        #: The perturbed copy in the slots, or None (see :meth:`set_perturbed`).
        self.perturbation: Optional[PerturbedPair] = None
        #: The Match dock's result (a MatchResult: the matched pairs, their errors and colors),
        #: or None; dropped whenever the meshes, their descriptors or the ground truth change.
        self.match = None
        #: Whether the scene draws :attr:`match`'s lines.
        self.match_lines_visible = True
        #: A data set's grid (core.batch.SetGrid) and its meshes' hashes, or None (see
        #: :meth:`set_dataset_grid`).
        self.dataset_grid = None
        self._dataset_members: frozenset = frozenset()
        #: Why there are no descriptors although a spectrum is there (one line for the user,
        #: e.g. two spectra that share no eigenvalue range), else None; set with every
        #: ``descriptors_changed``.
        self.descriptors_problem: Optional[str] = None
        #: Where a parameter change's descriptors are computed: a callable taking a
        #: :class:`DescriptorRequest` that later hands its result to :meth:`receive_descriptors`
        #: (the window runs them in a thread); None computes them on the caller's thread.
        self.descriptor_runner = None
        self._descriptor_number = 0  # requests asked for
        self._shown_number = 0  # the request whose descriptors are there
        self._descriptor_epoch = 0  # meshes and spectra as they are; results of before drop
        self._pending: Optional[DescriptorRequest] = None
        #: key → (grid, descriptors), oldest first (see DESCRIPTOR_CACHE_BYTES)
        self._descriptor_cache: OrderedDict = OrderedDict()
        self.counts = {"spectra": 0, "descriptors": 0, "distances": 0}
        for name in ("mesh_changed", "spectrum_changed", "descriptors_changed",
                     "parameters_changed", "pick_changed", "distances_changed",
                     "correspondence_changed", "slots_swapped", "field_changed",
                     "perturbation_changed", "match_changed", "cache_changed"):
            setattr(self, name, Event(name))

    # ------------------------------------------------------------------ slots

    def set_mesh(self, slot: int, mesh: Optional[Mesh], source=None) -> None:
        """Put ``mesh`` into ``slot`` (``None`` empties it). Its spectrum comes later.

        ``source`` is where it came from (a :data:`~.sources.MeshSource`, or a file's path).
        A pick on this slot is dropped; a pick on the other slot is kept.
        """
        if isinstance(source, (str, Path)):
            source = FileSource(str(source))
        old = self.slots[slot].mesh
        self.slots[slot] = Slot(mesh=mesh, source=source)
        # the distances and matches were the old mesh's: no event below may index them with
        # the new mesh's vertices (or with a new ground truth); they come back with the
        # descriptors
        self.distances = [None, None]
        self.matches = None
        if self.pick is not None and self.pick.slot == slot:
            self.pick = None
            self.pick_changed.emit(None)
        if self.correspondence is not None and (mesh is None or old is None
                                                or mesh.hash != old.hash):
            # a ground truth belongs to the two meshes it was made for (re-reading the same
            # file keeps it; any other mesh drops it, even one with fitting vertex counts)
            self.correspondence = None
            self.correspondence_path = None
            self.correspondence_changed.emit()
        self._drop_match()
        self.mesh_changed.emit(slot)
        self._update_descriptors()

    def set_spectrum(self, slot: int, spectrum: Spectrum) -> None:
        """Give ``slot`` its spectrum (from a background job), then recompute descriptors."""
        current = self.slots[slot]
        if current.mesh is None or spectrum.mesh_hash != current.mesh.hash:
            raise ValueError(f"the spectrum does not belong to the mesh in slot "
                             f"{SLOT_NAMES[slot]}")
        self.counts["spectra"] += 1
        current.full_spectrum = spectrum
        current.squared32 = np.square(spectrum.evecs, dtype=np.float32)
        current.spectrum = spectrum.truncated(min(spectrum.k, self.parameters.n_eigenpairs))
        self.spectrum_changed.emit(slot)
        self._update_descriptors()

    def needs_spectrum(self, slot: int) -> bool:
        """The slot has a mesh whose stored spectrum has fewer eigenpairs than N asks for
        (and the mesh could give more)."""
        current = self.slots[slot]
        if current.mesh is None:
            return False
        if current.full_spectrum is None:
            return True
        full = current.full_spectrum
        could = current.mesh.n_vertices - full.n_components - 1
        return full.k < min(self.parameters.n_eigenpairs, could)

    def swap(self) -> None:
        """Exchange A and B, keeping the pick on the same mesh."""
        self._drop_match()  # its lines go from A to B
        self.slots.reverse()
        if self.correspondence is not None:
            # the map still goes from the same mesh to the same mesh; only its slot moved
            self.correspondence_slot = 1 - self.correspondence_slot
            self.correspondence_changed.emit()
        if self.pick is not None:
            self.pick = Pick(1 - self.pick.slot, self.pick.vertex)
        self.slots_swapped.emit()
        for slot in (0, 1):
            self.mesh_changed.emit(slot)
        self._update_descriptors()
        self.pick_changed.emit(self.pick)

    def set_perturbed(self, slot: int, mesh: Mesh, source, original: Mesh,
                      result: Perturbation) -> None:
        """Put the perturbed copy ``result.mesh`` (= ``mesh``) of ``original`` into ``slot``
        (B: a ground truth maps B → A), with its ground truth as the session's correspondence.

        Raises
        ------
        ValueError
            ``slot`` is not B, or ``original`` is not the mesh in A (it was replaced meanwhile).
        """
        if slot != 1:
            raise ValueError("a perturbed copy goes into B (its ground truth maps B → A)")
        other = self.slots[1 - slot].mesh
        if other is None or other.hash != original.hash:
            raise ValueError(f"{SLOT_NAMES[1 - slot]} is no longer the mesh the copy was made "
                             "from; the copy is dropped")
        # the lab's state first: every event below already sees the new pair
        self.perturbation = PerturbedPair(original.hash, result,
                                          Correspondence(result.ground_truth,
                                                         original.n_vertices))
        self.set_mesh(slot, mesh, source)  # drops the ground truth of the mesh it replaces
        self.perturbation_changed.emit()
        # B's map to A is the session's ground truth: the green marker and the Pick dock show
        # the true correspondent, none where a vertex has none (a hole, say)
        self.set_correspondence(self.perturbation.truth)

    def perturbation_slots(self) -> Optional[tuple[int, int]]:
        """(slot of the original, slot of the copy) when both of :attr:`perturbation` are in
        the session, else None."""
        pair = self.perturbation
        if pair is None:
            return None
        hashes = [s.mesh.hash if s.mesh is not None else None for s in self.slots]
        for source in (0, 1):
            if hashes[source] == pair.source_hash and hashes[1 - source] == pair.result.mesh.hash:
                return source, 1 - source
        return None

    # ------------------------------------------------------------------ parameters

    def set_parameters(self, **changes) -> frozenset:
        """Change parameters and recompute from the latest step they invalidate.

        Returns the names that actually changed.
        """
        new = replace(self.parameters, **changes).validated()
        if new.band is not None:
            low, high = float(new.band[0]), float(new.band[1])
            new = replace(new, band=(min(low, high), max(low, high)))
        changed = frozenset(name for name in changes
                            if getattr(new, name) != getattr(self.parameters, name))
        if not changed:
            return changed
        self.parameters = new
        if "n_eigenpairs" in changed:
            for current in self.slots:
                if current.full_spectrum is not None:
                    current.spectrum = current.full_spectrum.truncated(
                        min(current.full_spectrum.k, new.n_eigenpairs))
        self.parameters_changed.emit(changed)
        if changed & _DESCRIPTOR_PARAMETERS:
            self._update_descriptors(background=True)
        elif changed & (_DISTANCE_PARAMETERS | _CORRESPONDENCE_PARAMETERS):
            self._update_distances()
        return changed

    def reset_to_paper(self) -> frozenset:
        """Set :data:`PAPER_PARAMETERS`; returns the names that changed."""
        return self.set_parameters(**PAPER_PARAMETERS)

    def carried_parameters(self) -> Optional[str]:
        """In words, the band and σ that differ from the paper's (what a new pair inherits
        from the old one), or None when both are the paper's."""
        p, parts = self.parameters, []
        if p.band is not None:
            unit = "log E" if p.kind == "wks" else "log t"
            parts.append(f"band {p.band[0]:.2f} … {p.band[1]:.2f} ({unit})")
        if p.variance != PAPER_PARAMETERS["variance"]:
            parts.append(f"σ = {p.variance:g} δ")
        return " and ".join(parts) or None

    # ------------------------------------------------------------------ pick

    def set_pick(self, slot: int, vertex: int) -> None:
        """Pick ``vertex`` of the mesh in ``slot``; recomputes the distances."""
        current = self.slots[slot]
        if current.mesh is None:
            raise ValueError(f"slot {SLOT_NAMES[slot]} holds no mesh")
        if not 0 <= vertex < current.mesh.n_vertices:
            raise ValueError(f"vertex {vertex} is outside 0..{current.mesh.n_vertices - 1}")
        self.pick = Pick(int(slot), int(vertex))
        self.pick_changed.emit(self.pick)
        self._update_distances()

    def not_ready_reason(self, slot: int) -> Optional[str]:
        """Why a vertex of ``slot`` cannot be picked now, in words for the user (None when it
        can): no mesh, no spectrum yet, or why the descriptors could not be computed."""
        current = self.slots[slot]
        name = SLOT_NAMES[slot]
        if current.ready:
            return None
        if current.mesh is None:
            return f"{name} holds no mesh"
        if current.spectrum is None:
            return f"{name} has no spectrum yet"
        return self.descriptors_problem or f"{name} has no descriptors"

    def clear_pick(self) -> None:
        self.pick = None
        self.pick_changed.emit(None)
        self._update_distances()

    def set_field_column(self, column: Optional[int]) -> None:
        """The descriptor column an energy (or time) field shows, or None for none."""
        column = None if column is None else int(column)
        if column != self.field_column:
            self.field_column = column
            self.field_changed.emit()

    # ------------------------------------------------------------------ matching

    def set_match(self, result) -> None:
        """The Match dock's result for the pair as it is now (or None)."""
        self.match = result
        self.match_changed.emit()

    def show_match_lines(self, visible: bool) -> None:
        if bool(visible) != self.match_lines_visible:
            self.match_lines_visible = bool(visible)
            self.match_changed.emit()

    def _drop_match(self) -> None:
        if self.match is not None:
            self.set_match(None)

    # ------------------------------------------------------------------ correspondence

    def set_correspondence(self, mapping, path: Optional[str] = None, slot: int = 1):
        """Set the ground truth B → A, or clear it with None.

        Parameters
        ----------
        mapping : Correspondence, (n_B,) int, or None
            For each vertex of B (slot 1) the vertex of A it corresponds to, −1 for none (as
            :meth:`Correspondence.read <wksviewer.core.correspondence.Correspondence.read>`
            gives it, or the ``ground_truth`` of a :class:`~wksviewer.core.perturb.Perturbation`).
        path : str, optional
            The file it came from (None for a map made in the session).
        slot : int
            The slot whose vertices the map is indexed by: 1 (B, the usual), or 0 for a map
            A → B (a file loaded for B before the slots were swapped, as a session saved after
            a swap restores it).

        Raises
        ------
        CorrespondenceError
            A map that does not fit the meshes in the slots.
        """
        if mapping is not None:
            if isinstance(mapping, Correspondence):
                mapping = mapping.source_of_target
            mapping = np.asarray(mapping)
            listed, other = SLOT_NAMES[slot], SLOT_NAMES[1 - slot]
            n_other, n_listed = (self.slots[i].mesh.n_vertices
                                 if self.slots[i].mesh is not None else None
                                 for i in (1 - slot, slot))
            if mapping.ndim != 1 or not np.issubdtype(mapping.dtype, np.integer):
                raise CorrespondenceError(f"a ground truth is a (n_{listed},) integer map, got "
                                          f"{mapping.dtype} {mapping.shape}")
            if n_listed is not None and mapping.shape[0] != n_listed:
                raise CorrespondenceError(f"the ground truth has {mapping.shape[0]} entries, "
                                          f"but {listed} has {n_listed} vertices")
            top = n_other if n_other is not None else int(mapping.max(initial=-1)) + 1
            if mapping.size and (mapping.min() < -1 or mapping.max() >= top):
                raise CorrespondenceError(f"the ground truth holds {mapping.min()}.."
                                          f"{mapping.max()}, but a vertex of {other} is -1 "
                                          f"(none) or 0..{top - 1}")
            mapping = Correspondence(mapping, top)
        self.correspondence = mapping
        self.correspondence_slot = slot if mapping is not None else 1
        self.correspondence_path = path if mapping is not None else None
        self._drop_match()
        self.correspondence_changed.emit()
        self._update_distances()

    def source_of_target(self) -> Optional[np.ndarray]:
        """(n_B,) int64: for each vertex of B the vertex of A (−1: none), or None without a
        ground truth. After a swap the stored map goes A → B and is inverted here (where several
        vertices of A map to one of B, the lowest index is taken)."""
        return self._map_from(1)

    def target_of_source(self) -> Optional[np.ndarray]:
        """(n_A,) int64: for each vertex of A a vertex of B it corresponds to (−1: none; the
        lowest index where several do), or None without a ground truth."""
        return self._map_from(0)

    def _map_from(self, slot: int) -> Optional[np.ndarray]:
        c = self.correspondence
        if c is None:
            return None
        return c.source_of_target if slot == self.correspondence_slot else c.target_of_source()

    def vertex_order_applies(self) -> bool:
        """Both meshes are there and have the same vertex count."""
        a, b = (s.mesh for s in self.slots)
        return a is not None and b is not None and a.n_vertices == b.n_vertices

    def true_correspondent(self) -> Optional[int]:
        """The vertex on the other mesh that truly corresponds to the pick, if known, else None.

        A ground truth (file or Perturb dock) wins over vertex order. For a pick on the mesh
        the map is indexed by (B, as loaded) it is the map's entry, None for −1. For a pick on
        the other mesh it is a vertex whose entry is the pick, None if there is none; where
        several are (B finer than A there), the one with the smallest feature distance to the
        pick, the lowest index among equals or while distances are not there yet.
        """
        if self.pick is None or self.slots[1 - self.pick.slot].mesh is None:
            return None
        vertex = self.pick.vertex
        c = self.correspondence
        if c is not None:
            if self.pick.slot == self.correspondence_slot:
                true = int(c.source_of_target[vertex])
                return true if true >= 0 else None
            hits = c.targets(vertex)  # increasing index
            if hits.size == 0:
                return None
            d = self.distances[1 - self.pick.slot]
            if hits.size > 1 and d is not None:
                return int(hits[np.argmin(d[hits])])  # argmin: the first of equal distances
            return int(hits[0])
        if self.parameters.vertex_order and self.vertex_order_applies():
            return vertex
        return None

    def rank_of(self, vertex: int) -> Optional[int]:
        """Rank of ``vertex`` of the other mesh among all its vertices by distance from the pick:
        the core's convention (:func:`~wksviewer.core.distance.rank_of`: vertices ahead in
        (distance, index) order, 0 = the best match; the docks show rank + 1)."""
        if self.matches is None:
            return None
        d = self.distances[self.matches.target]
        if d is None:
            return None
        return rank_of(d, vertex)

    # ------------------------------------------------------------------ derived

    @property
    def band_columns(self) -> Optional[tuple[int, int]]:
        """The band as (start, stop) descriptor columns, or None without descriptors."""
        if self.descriptors is None:
            return None
        band = self.parameters.band
        if band is None:
            return 0, int(self.descriptors.axis.shape[0])
        return self.descriptors.band_columns(*band)

    @property
    def kind_name(self) -> str:
        return DESCRIPTOR_NAMES[self.parameters.kind]

    def set_dataset_grid(self, grid, members=()) -> None:
        """Compare meshes of one data set on the set's grid (a
        :class:`~wksviewer.core.batch.SetGrid`, from a batch output): used while both slots
        hold meshes whose content hashes are in ``members`` and N, M and σ are those the grid
        was made with (:attr:`dataset_grid_in_use`); ``None`` forgets it."""
        self.dataset_grid = grid
        self._dataset_members = frozenset(members) if grid is not None else frozenset()
        self._update_descriptors()

    @property
    def dataset_grid_in_use(self) -> bool:
        """The descriptors are on the data set's grid rather than the pair's own."""
        grid = self.dataset_grid
        if grid is None or any(s.mesh is None or s.mesh.hash not in self._dataset_members
                               for s in self.slots):
            return False
        p, made = self.parameters, grid.settings
        return (p.n_eigenpairs, p.n_energies, p.variance, MARGIN) == \
            (made.k, made.n_energies, made.sigma_steps, made.margin)

    def _dataset_grid_for_kind(self):
        """The data set's grid for the descriptor kind when it applies, else None."""
        return self.dataset_grid.for_kind(self.parameters.kind) \
            if self.dataset_grid_in_use else None

    @property
    def descriptors_pending(self) -> bool:
        """New descriptors were asked of :attr:`descriptor_runner` and have not come yet (the
        ones there still belong to the parameters before)."""
        return self._pending is not None

    def _update_descriptors(self, background: bool = False) -> None:
        """Recompute the descriptors, on this thread or — for a parameter change, when the
        window gave a :attr:`descriptor_runner` and the meshes already have descriptors —
        through the runner, whose results :meth:`receive_descriptors` takes."""
        self._descriptor_number += 1
        ready = tuple(i for i, s in enumerate(self.slots) if s.spectrum is not None)
        if (background and self.descriptor_runner is not None and ready
                and self.descriptors is not None and tuple(sorted(self._columns)) == ready):
            grid = self._dataset_grid_for_kind()
            cached = self._cached_descriptors(_descriptor_key(
                self._descriptor_epoch, ready, self.parameters,
                [self.slots[i].spectrum for i in ready], grid), grid)
            if cached is not None:  # computed before: at once (a result on its way drops)
                self._pending = None
                self._shown_number = self._descriptor_number
                self._apply_descriptors(ready, cached)
                return
            self._pending = DescriptorRequest(
                self._descriptor_number, self._descriptor_epoch, ready,
                tuple(Slot(spectrum=self.slots[i].spectrum, squared32=self.slots[i].squared32)
                      for i in ready), self.parameters, grid)
            self.descriptor_runner(self._pending)
            return
        # the meshes or spectra changed (or no runner): at once, and every result still on
        # its way belongs to what was there before
        self._descriptor_epoch += 1
        self._descriptor_cache.clear()
        self._pending = None
        self._shown_number = self._descriptor_number
        descriptors, problem = None, None
        if ready:
            grid = self._dataset_grid_for_kind()
            try:
                descriptors = fast_descriptors([self.slots[i] for i in ready], self.parameters,
                                               grid)
            except ValueError as exc:  # e.g. spectra that share no eigenvalue range
                problem = f"no descriptors for {self._names(ready)}: {exc}"
                # one mesh's spectrum may be the trouble (a few vertices: one eigenvalue):
                # the other keeps its descriptors, alone
                ready, descriptors = self._descriptors_alone(ready, grid)
                if descriptors is not None:
                    problem += f"; {self._names(ready)} is shown alone"
            else:
                self._keep_descriptors(_descriptor_key(
                    self._descriptor_epoch, ready, self.parameters,
                    [self.slots[i].spectrum for i in ready], grid), grid, descriptors)
        self._apply_descriptors(ready, descriptors, problem)

    def _names(self, slots) -> str:
        """"A (its file name)" and "B (…)" of ``slots``, in words."""
        return " and ".join(f"{SLOT_NAMES[i]} ({self.slots[i].mesh.name})" for i in slots)

    def _descriptors_alone(self, ready, grid):
        """(slots, descriptors) of the one slot of ``ready`` whose descriptors can be computed
        without the other, or (ready, None)."""
        if len(ready) < 2:
            return ready, None
        alone = []
        for i in ready:
            try:
                alone.append(((i,), fast_descriptors([self.slots[i]], self.parameters, grid)))
            except ValueError:
                continue
        return alone[0] if len(alone) == 1 else (ready, None)

    def _cached_descriptors(self, key, grid) -> Optional[Descriptors]:
        entry = self._descriptor_cache.get(key)
        if entry is None or entry[0] is not grid:
            return None
        self._descriptor_cache.move_to_end(key)
        return entry[1]

    def _keep_descriptors(self, key, grid, descriptors) -> None:
        if key[0] != self._descriptor_epoch or descriptors is None:
            return
        self._descriptor_cache[key] = (grid, descriptors)
        self._descriptor_cache.move_to_end(key)
        total = sum(d.stacked.nbytes for _, d in self._descriptor_cache.values())
        while total > DESCRIPTOR_CACHE_BYTES and len(self._descriptor_cache) > 1:
            _, (_, dropped) = self._descriptor_cache.popitem(last=False)
            total -= dropped.stacked.nbytes

    def receive_descriptors(self, request: "DescriptorRequest", descriptors,
                            problem: Optional[str] = None) -> bool:
        """The runner's result for ``request`` (None, with the ``problem`` in one line, if it
        could not be computed). Applied if it is newer than what is shown and the meshes are
        still the ones it was computed for (a result that newer requests overtook is still
        shown while they compute: a drag of σ shows as many steps as the machine computes, the
        last one always); returns whether it was applied."""
        if request.epoch != self._descriptor_epoch:
            return False
        self._keep_descriptors(request.key, request.grid, descriptors)
        if request.number <= self._shown_number:
            return False
        self._shown_number = request.number
        if self._pending is not None and self._pending.number <= request.number:
            self._pending = None
        self._apply_descriptors(request.slots, descriptors, problem)
        return True

    def _apply_descriptors(self, ready, descriptors, problem: Optional[str] = None) -> None:
        self._drop_match()
        for current in self.slots:
            current.values32 = None
        self.descriptors = descriptors
        self.descriptors_problem = problem
        self._columns = {}
        if descriptors is not None:
            self.counts["descriptors"] += 1
            self._columns = {slot: j for j, slot in enumerate(ready)}
            for slot, j in self._columns.items():
                self.slots[slot].values32 = descriptors.values[j]
        self.descriptors_changed.emit()
        self._update_distances()

    def _update_distances(self) -> None:
        self.distances = [None, None]
        self.matches = None
        pick = self.pick
        if pick is not None and self.descriptors is not None and self.slots[pick.slot].ready:
            self.counts["distances"] += 1
            together = self.descriptors.distances(self._columns[pick.slot], pick.vertex,
                                                  self.band_columns)
            for slot, j in self._columns.items():
                self.distances[slot] = together[j]
            other = 1 - pick.slot
            if self.distances[other] is not None:
                k = min(self.parameters.n_matches, self.distances[other].shape[0])
                best = best_matches(self.distances[other], k)
                self.matches = Matches(other, best, self.distances[other][best])
        self.distances_changed.emit()

    # ------------------------------------------------------------------ reading

    def summary(self) -> dict:
        """What the info panel shows about the pick, as plain values (None where unknown)."""
        info = {"pick": self.pick, "position": None, "best": None, "best_distance": None,
                "true": None, "true_rank": None, "true_distance": None}
        if self.pick is None:
            return info
        mesh = self.slots[self.pick.slot].mesh
        info["position"] = tuple(float(x) for x in mesh.vertices[self.pick.vertex])
        if self.matches is not None and self.matches.indices.size:
            info["best"] = int(self.matches.indices[0])
            info["best_distance"] = float(self.matches.distances[0])
        true = self.true_correspondent()
        if true is not None:
            info["true"] = true
            if self.matches is not None:
                info["true_rank"] = self.rank_of(true)
                info["true_distance"] = float(self.distances[self.matches.target][true])
        return info
