"""Parameter paths: the one reading of ``section.field`` and its keyword ``section__field``.

A parameter's canonical name is its dotted path (TOML tables, error messages, Monte
Carlo columns); :meth:`hasctl.parameters.HASParameters.replace` takes it as a keyword.
Both functions are re-exported by :mod:`hasctl.parameters`, their public home.
"""

from __future__ import annotations

from .errors import ParameterError

__all__ = ["split_parameter_path", "parameter_keyword"]


def split_parameter_path(path: str) -> tuple[str, str]:
    """``"sha.bulk_modulus"`` -> ``("sha", "bulk_modulus")``: the one reading of a path.

    A parameter's canonical name is its dotted path ``section.field`` (TOML tables, error
    messages, Monte Carlo columns); :meth:`~hasctl.parameters.HASParameters.replace` takes
    the same path as the keyword ``section__field`` (:func:`parameter_keyword`), also read
    here.

    Parameters
    ----------
    path : str
        ``"section.field"`` or ``"section__field"`` (e.g. ``"sha.bulk_modulus"`` [Pa]).

    Returns
    -------
    (str, str)
        Section and field name (not checked against the dataclasses).

    Raises
    ------
    ParameterError
        Neither separator in ``path``.
    """
    for sep in (".", "__"):
        section, found, name = path.partition(sep)
        if found and section and name:
            return section, name
    raise ParameterError(f"parameter path '{path}' must be written section.field (or "
                         "section__field as a keyword), e.g. sha.bulk_modulus")


def parameter_keyword(path: str) -> str:
    """The keyword of :meth:`~hasctl.parameters.HASParameters.replace` for a parameter path.

    Parameters
    ----------
    path : str
        ``"sha.bulk_modulus"`` (or already ``"sha__bulk_modulus"``), a field in SI units
        (here [Pa]).

    Returns
    -------
    str
        ``"sha__bulk_modulus"``.
    """
    section, name = split_parameter_path(path)
    return f"{section}__{name}"
