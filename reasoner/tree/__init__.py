"""The activity model's trees: C4.5 as Weka's J48, the two-step model, its codes and files.

Modules, one job each:

* :mod:`.c45` -- the C4.5 learner and predictor (:class:`C45`), grown by
  :mod:`.grow` with the criteria of :mod:`.measures` and Weka's number
  semantics (:mod:`.weka`); its records are in :mod:`.nodes`;
* :mod:`.compile` (a tree as a Python function), :mod:`.j48_text` (J48's
  printout) and :mod:`.dot` (Graphviz);
* :mod:`.codes` -- the integer code of an attribute combination;
* :mod:`.model` -- the activity model (two trees compiled to tables);
* :mod:`.training` -- samples and learning; :mod:`.cart` -- CART for comparison;
* :mod:`.persist` -- model files; :mod:`.table` -- CSV and ARFF tables.
"""
from .c45 import C45, C45_FORMAT
from .codes import BIT, TRUE_VALUE, both_code, code_of, frame_codes, hand_code, pattern_bits, values_of
from .measures import add_errs, gain_ratio, info_gain
from .model import ALGORITHMS, MODEL_FORMAT, NO_ACTIVITY, ActivityModel, ModelError
from .nodes import Attribute, Node, Path
from .persist import default_model_path, load_model, load_tree, save_model, save_tree
from .table import TableError, read_arff, read_csv, read_table
from .training import (SampleSet, Training, TrainingError, definition_at, extend_model, governed,
                       samples_from_recordings, train_from_recordings, train_from_samples, train_from_table,
                       train_model, unknown_codes)

__all__ = ["C45", "C45_FORMAT", "Attribute", "Node", "Path", "add_errs", "gain_ratio", "info_gain",
           "TRUE_VALUE", "BIT", "code_of", "values_of", "pattern_bits", "hand_code", "both_code", "frame_codes",
           "NO_ACTIVITY", "ALGORITHMS", "MODEL_FORMAT", "ActivityModel", "ModelError",
           "default_model_path", "load_model", "save_model", "load_tree", "save_tree",
           "TableError", "read_table", "read_csv", "read_arff",
           "SampleSet", "Training", "TrainingError", "samples_from_recordings",
           "train_from_recordings", "train_from_samples", "train_from_table", "train_model", "governed", "definition_at",
           "extend_model", "unknown_codes"]
