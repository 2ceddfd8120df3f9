"""How well a descriptor finds true correspondences: the hit rate of the paper's Fig. 8 and
Kim et al.'s geodesic error curve, for a pair with a known
:class:`~wksviewer.core.correspondence.Correspondence`.

:mod:`.references` chooses reference points on A, :mod:`.ranks` ranks the true correspondent
among B's vertices, :mod:`.metrics` turns ranks and errors into scores, :mod:`.pipeline` runs a
pair, :mod:`.report` prints, writes and plots it.
"""

from .metrics import (NOISE_LEVEL, PRINCETON_THRESHOLD, PRINCETON_THRESHOLDS,
                      DescriptorEvaluation, PairedComparison, compare_paired, geodesic_errors,
                      hit_rate_at, hit_rate_curve, princeton_curve, standard_error)
from .pipeline import QUICK_PERCENT, QUICK_REFERENCES, evaluate_pair, random_hit_rate
from .ranks import match_ranks
from .references import FPS_SPACES, ReferenceSpec, choose_references, parse_references
from .report import (SUMMARY_PERCENTS, Evaluation, plot_evaluation, plot_formats, plot_path,
                     summary_table, write_csv)

__all__ = ["ReferenceSpec", "parse_references", "choose_references", "match_ranks",
           "hit_rate_curve", "hit_rate_at", "princeton_curve", "geodesic_errors",
           "DescriptorEvaluation", "Evaluation", "evaluate_pair", "random_hit_rate",
           "QUICK_REFERENCES", "QUICK_PERCENT", "standard_error",
           "PairedComparison", "compare_paired", "FPS_SPACES", "write_csv", "plot_evaluation",
           "plot_formats", "plot_path",
           "summary_table", "SUMMARY_PERCENTS", "PRINCETON_THRESHOLD", "PRINCETON_THRESHOLDS",
           "NOISE_LEVEL"]
