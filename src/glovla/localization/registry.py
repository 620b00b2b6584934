"""Localizer specs -> localizers (see :mod:`glovla.localization`): one table of forms."""

from __future__ import annotations

from glovla.localization.base import DEFAULT_LOCALIZER, Localizer, LocalizerSpecError

#: spec forms, for error messages
FORMS = ("privileged", "noisy:SIGMA_CM", "depth", "learned", "learned:CKPT_DIR", "segmenter://HOST:PORT")


def localizer_names() -> tuple[str, ...]:
    return FORMS


def make_localizer(spec: str | None) -> Localizer:
    """A localizer from its spec (see :mod:`glovla.localization`); ``None`` is ``privileged``."""
    spec = DEFAULT_LOCALIZER if spec is None else str(spec).strip()
    if spec == "privileged":
        from glovla.localization.privileged import PrivilegedLocalizer

        return PrivilegedLocalizer()
    if spec.startswith("noisy:"):
        from glovla.localization.noisy import NoisyLocalizer

        try:
            sigma = float(spec.split(":", 1)[1])
        except ValueError:
            raise LocalizerSpecError(f"localizer {spec!r}: SIGMA must be a number of cm, e.g. noisy:2") from None
        return NoisyLocalizer(sigma_cm=sigma)
    if spec == "depth":
        from glovla.localization.depth import DepthLocalizer

        return DepthLocalizer()
    if spec == "learned" or spec.startswith("learned:"):
        from glovla.localization.learned import LearnedLocalizer

        return LearnedLocalizer.from_spec(spec)
    if spec.startswith("segmenter://"):
        from glovla.localization.segmenter import SegmenterLocalizer

        return SegmenterLocalizer.from_url(spec)
    raise LocalizerSpecError(f"unknown localizer {spec!r}; valid forms: {', '.join(FORMS)}")
