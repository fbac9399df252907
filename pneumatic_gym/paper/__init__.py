"""The paper's simulations (a)-(l): the figures read off each trajectory (:mod:`.features`,
:mod:`.figures`) and the reproduction command (:mod:`.reproduce`: ``python -m pneumatic_gym.paper``,
``pneumatic-gym paper``). The calibration that fitted the preset to them is a study
(``studies/calibrate.py`` in the repository)."""
