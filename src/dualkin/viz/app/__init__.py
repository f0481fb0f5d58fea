"""The dual view (what ``dualkin view`` runs): the numbers (:mod:`.dual_geometry`), the
trajectories animated (:mod:`.trajectory`), drawing them (:mod:`.draw`) and the
:func:`~.view.view` call that computes, draws, frames and exports."""
