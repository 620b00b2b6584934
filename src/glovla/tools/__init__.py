"""Tools that run on top of everything else: LIBERO-Challenge feasibility with the privileged
expert (:mod:`glovla.tools.feasibility`) and pictures of scenes (:mod:`glovla.tools.preview`)."""
