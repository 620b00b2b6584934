"""The paper's studies as resumable plans of the existing jobs (``glovla study``).

- ``data-efficiency`` (the paper's table "Data efficiency on LIBERO-Challenge (task 1)"): FullVLA
  vs GloVLA trained on 10, 30 and 50 source demos of one task.
- ``radius`` (Fig. 5): GloVLA over eight extraction-radius pairs (r_o, r_b), each with its own
  clips and grasp/place policies.
- ``offsets`` (Fig. 6): GloVLA over levels of the four handoff parameters rho_o, rho_b, z_g, z_p
  (evaluation only: the same policies under other transport configs).

Every study is evaluated under the same conditions: the clean scene and one fixed easy
LIBERO-Challenge scene per perturbation type (:data:`glovla.studies.plan.CONDITIONS`).
:mod:`glovla.studies.plan` builds a study's steps and cells, :mod:`glovla.studies.run` runs them
(each step resumes or is skipped when done), :mod:`glovla.studies.tables` and
:mod:`glovla.studies.plots` turn the records into the study's report section.
"""
