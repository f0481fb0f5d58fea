"""The dual view (what ``dualkin view`` runs): the numbers (:mod:`.dual_geometry`, from the
bridge's public API: dual FK, twists, Jacobians, the trajectories of
:mod:`dualkin.bridge.trajectory`), drawing them (:mod:`.draw`) and the :func:`~.view.view`
call that computes, draws, frames and exports."""
