"""The validation report's findings, built from computed facts (never hand-written: a
statement about a band is made only from that band's computed origin).

Every sentence is a template filled with computed values: the origin of each unstable
band (:mod:`linear_models.band_origin`: which resonance of which whirls, the crossing
speed, the Floquet exponent's imaginary part, the energy of the unstable solution), what
the multibody model confirmed at which speeds (the validate sweep's points), and the
bands of the mutated models with their origins. Which words appear (principal or
combination resonance, "confirms" or "does NOT confirm", "agrees" or "disagrees") is
decided by those numbers, never written in advance.

Statements about the paper (Bienert & Regnet, Vibration 2026, 9(1), 3) appear only when
the description *is* the paper's glider: equal, within :data:`MATCH_RTOL` per number, to
the embedded :func:`physical_description.default_description` (the paper's statements
are for f_dJ = 1 and zeta = 2 %, so another damping or asymmetry is another rotor). The
paper's statements are the constants below, each with its place in the paper; each
finding about the paper cites the computed number it is compared with.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from linear_models.band_origin import BandOrigin, band_origin
from linear_models.campbell import ORDERS, critical_speeds
from physical_description import Description, default_description

from comparisons.results import defaults
from comparisons.harness.mutations import MUTATIONS

__all__ = ["Finding", "build_findings", "is_paper_glider", "PAPER_BAND_RPM", "MATCH_RTOL"]

#: Sec. 5 (Fig. 6): "there remains a risk at lower rpm speeds around 1100 rpm"; Sec. 6:
#: "borderline around 1125 rpm".
PAPER_BAND_RPM = (1100.0, 1125.0)
#: Sec. 5 (Fig. 7): at 1125 rpm "one multiplier is minimal above 1.0" (unstable).
PAPER_FIG7 = (defaults.PAPER_SPEEDS_RPM[0], True)
#: Sec. 5 (Fig. 8): at 2500 rpm "all multipliers below 1.0" (stable).
PAPER_FIG8 = (defaults.PAPER_SPEEDS_RPM[1], False)
#: Sec. 3 (Fig. 4, measured run-down): "resonance effects ... in the range of 1250 rpm".
PAPER_RUNDOWN_RESONANCE_RPM = 1250.0
#: Numbers of a description match the embedded glider within this relative tolerance
#: (a TOML written by ``rotorstab init`` and read back round-trips to ~1e-16).
MATCH_RTOL = 1e-9
#: A mutated model's band counts as moved when an edge differs by more than this from the
#: verified band (edges are refined to 0.05 rpm; the damping mutation moves them 0.2 rpm).
MOVED_BAND_RPM = 1.0
#: The paper states its band only as "around 1100 rpm" / "borderline around 1125 rpm": a
#: mutated model's band within one width of that range (25 rpm) of it is "at" the paper's band.
PAPER_NEAR_RPM = PAPER_BAND_RPM[1] - PAPER_BAND_RPM[0]
#: r = |Im rho| / (Omega_P/2) within this of 0 or 1 is a real multiplier (Floquet ~1e-11).
REAL_MULTIPLIER_TOL = 1e-6


@dataclass(frozen=True)
class Finding:
    """One finding: its sentence and the computed numbers it rests on.

    Attributes
    ----------
    topic : "band", "confirmation", "mutation" or "paper".
    text : the sentence.
    evidence : ((name, value), ...) of the numbers cited, SI units / rpm in the names.
    """

    topic: str
    text: str
    evidence: tuple[tuple[str, Any], ...]

    def to_dict(self) -> dict:
        return {"topic": self.topic, "text": self.text, "evidence": dict(self.evidence)}


# ---------------------------------------------------------------------------------
# is this the paper's glider?
# ---------------------------------------------------------------------------------
def _same(a: Any, b: Any) -> bool:
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return bool(np.isclose(float(a), float(b), rtol=MATCH_RTOL, atol=0.0))
    return a == b


#: The parts of a description that make it the paper's glider (the ``[rig]`` table only
#: describes how it is measured, not what it is).
PAPER_SECTIONS = ("tube", "rotor", "damping")


def is_paper_glider(desc: Description) -> bool:
    """True if ``desc``'s structure matches the embedded glider (every number within MATCH_RTOL)."""
    a, b = desc.to_dict(), default_description().to_dict()
    return all(_same(a[s], b[s]) for s in PAPER_SECTIONS)


# ---------------------------------------------------------------------------------
# sentences from band origins
# ---------------------------------------------------------------------------------
def _multiplier_words(r: float) -> str:
    if abs(r - 1.0) <= REAL_MULTIPLIER_TOL:
        return "a negative real multiplier"
    if abs(r) <= REAL_MULTIPLIER_TOL:
        return "a positive real multiplier"
    return "a complex multiplier pair"


def _whirl_name(whirl: str, mode: int) -> str:
    return f"{whirl} whirl of mode {mode}"


def origin_clause(o: BandOrigin) -> str:
    """What explains the band, as a clause filled from the computed origin."""
    r = o.exponent_imag_over_half_omega_p
    expo = f"the unstable Floquet exponent has Im rho = {r:.4f} Omega_P/2 ({_multiplier_words(r)})"
    if o.kind in ("forward-critical", "backward-critical"):
        return (f"the {o.order}x critical speed of the {_whirl_name(o.whirls[0], o.modes[0])} "
                f"({o.crossing_rpm:.1f} rpm) lies inside it, a principal parametric resonance of order {o.order}; "
                f"{expo}, {o.participation:.1%} of its energy in that whirl")
    if o.kind in ("sum-combination", "difference-combination"):
        sign = "+" if o.kind == "sum-combination" else "-"
        (w1, w2), (m1, m2) = o.whirls, o.modes
        return (f"the condition omega({_whirl_name(w1, m1)}) {sign} omega({_whirl_name(w2, m2)}) = "
                f"{o.order} Omega_P holds at {o.crossing_rpm:.1f} rpm inside it, a {o.kind.split('-')[0]} "
                f"combination resonance; {expo}, {o.participation:.1%} of its energy in those two whirls")
    parts = ", ".join(f"{_whirl_name(w, m)} {e:.0%}" for w, m, e in o.dominant_whirls) or "no single whirl"
    checked = (f"{len(o.conditions)} resonance conditions inside the band were checked and none matches"
               if o.conditions else "no resonance condition of the averaged system lies inside the band")
    return f"{checked} the unstable exponent (Im rho = {r:.4f} Omega_P/2; energy: {parts}): its origin is unexplained"


def _band_text(o: BandOrigin) -> str:
    return f"{o.band_rpm[0]:.1f}-{o.band_rpm[1]:.1f} rpm"


def _origin_evidence(o: BandOrigin) -> tuple[tuple[str, Any], ...]:
    return (("band_rpm", [float(x) for x in o.band_rpm]), ("kind", o.kind), ("modes", list(o.modes)),
            ("order", o.order), ("crossing_rpm", o.crossing_rpm),
            ("exponent_imag_over_half_omega_p", o.exponent_imag_over_half_omega_p),
            ("peak_rpm", o.peak_rpm), ("peak_real_exponent_1_s", o.peak_real_exponent_1_s))


def _band_finding(o: BandOrigin) -> Finding:
    text = (f"Unstable band {_band_text(o)} (max Re rho = {o.peak_real_exponent_1_s:+.4f} 1/s at "
            f"{o.peak_rpm:.1f} rpm): {origin_clause(o)}.")
    other = [c for c in o.campbell_crossings if o.kind not in ("forward-critical", "backward-critical")
             or (c.whirl, c.mode, c.order) != (o.whirls[0], o.modes[0], o.order)]
    if other:
        text += " Campbell crossings inside the band that do not explain it: " + ", ".join(
            f"{c.whirl} {c.order}x of mode {c.mode} at {c.speed_rpm:.1f} rpm" for c in other) + "."
    return Finding("band", text, _origin_evidence(o))


# ---------------------------------------------------------------------------------
# what the multibody model confirmed
# ---------------------------------------------------------------------------------
def _ok(points: Sequence[Mapping]) -> list[Mapping]:
    return [p for p in points if p.get("status") == "ok"]


def _confirmation(bands: Sequence[Sequence[float]], points: Sequence[Mapping], desc: Description) -> Finding:
    ok = _ok(points)
    n_agree = sum(1 for p in ok if p.get("verdict") == "agree")
    n_failed = len(points) - len(ok)
    sweep = f"over the sweep {n_agree} of {len(ok)} speeds agree" + (f", {n_failed} failed" if n_failed else "")
    if not bands:
        text = (f"No unstable band is predicted at zeta = {desc.damping.modal_damping_ratio:.3g}, "
                f"dJ = {desc.rotor.inertia_asymmetry_kg_m2:.4g} kg m^2; {sweep}.")
        return Finding("confirmation", text, (("n_agree", n_agree), ("n_ok", len(ok)), ("n_failed", n_failed)))
    inside = [p for p in ok if any(a <= p["speed_rpm"] <= b for a, b in bands)]
    n_in_agree = sum(1 for p in inside if p.get("verdict") == "agree")
    worst = max((abs(float(p["leading_delta_re_1_s"])) for p in inside), default=float("nan"))
    where = ", ".join(f"{a:.1f}-{b:.1f} rpm" for a, b in bands)
    if not inside:
        verb = "cannot confirm (no multibody speed lies inside)"
    else:
        verb = "confirms" if n_in_agree == len(inside) else "does NOT confirm"
    detail = (f": {n_in_agree} of {len(inside)} speeds inside agree (max |Delta Re rho| = {worst:.1e} 1/s there)"
              if inside else "")
    bad = [p["speed_rpm"] for p in inside if p.get("verdict") != "agree"]
    miss = f"; disagreeing inside: {', '.join(f'{s:.1f}' for s in bad)} rpm" if bad else ""
    text = f"The multibody model {verb} the predicted band(s) {where}{detail}{miss}; {sweep}."
    return Finding("confirmation", text, (
        ("bands_rpm", [list(map(float, b)) for b in bands]), ("n_inside", len(inside)),
        ("n_inside_agree", n_in_agree), ("max_abs_delta_inside_1_s", worst), ("n_agree", n_agree),
        ("n_ok", len(ok)), ("n_failed", n_failed), ("disagreeing_inside_rpm", bad)))


# ---------------------------------------------------------------------------------
# mutated models
# ---------------------------------------------------------------------------------
def _moved(band: Sequence[float], own: Sequence[Sequence[float]]) -> bool:
    return not any(abs(band[0] - a) <= MOVED_BAND_RPM and abs(band[1] - b) <= MOVED_BAND_RPM for a, b in own)


def mutation_origins(desc: Description, mutations: Sequence[Mapping], bands: Sequence[Sequence[float]], *,
                     basis_builder=None) -> dict[str, tuple[BandOrigin, ...]]:
    """Origins of the bands of every mutation (validate's ``mutations`` entries) that moved.

    ``basis_builder`` : on a fine mesh the :class:`~linear_models.mesh_policy.ModalBuilder` the
    mutations' band maps were solved on; each mutated model is projected on its basis
    (:class:`~linear_models.mesh_policy.ProjectedBuilder`), as its bands were found (the full
    64-DOF mast's mutated origins took minutes and ~3.5 GB). None: the full mesh.
    """
    from linear_models.mesh_policy import ProjectedBuilder

    out = {}
    for m in mutations:
        moved = [b for b in m.get("band_rpm", []) if _moved(b, bands)]
        if moved and m["name"] in MUTATIONS:
            build = MUTATIONS[m["name"]]
            if basis_builder is not None:
                build = ProjectedBuilder(build, basis_builder.basis, basis_builder.plane_pairs)
            out[m["name"]] = tuple(band_origin(desc, b, system_builder=build) for b in moved)
    return out


def _coincidence(o: BandOrigin) -> str:
    if not o.campbell_crossings:
        return ""
    cs = ", ".join(f"{c.whirl} {c.order}x critical speed of mode {c.mode} ({c.speed_rpm:.1f} rpm)"
                   for c in o.campbell_crossings)
    return f"; inside it lies the correct model's {cs}"


def _mutation_findings(mutations: Sequence[Mapping], origins: Mapping[str, Sequence[BandOrigin]],
                       n_ok: int) -> list[Finding]:
    out = []
    for m in mutations:
        for o in origins.get(m["name"], ()):
            text = (f"Mutation '{m['name']}': the band moves to {_band_text(o)}, where in that model "
                    f"{origin_clause(o)}{_coincidence(o)}. The multibody model rejects that model at "
                    f"{m['n_speeds_flagged']} of {n_ok} speeds.")
            out.append(Finding("mutation", text, (("mutation", m["name"]), *_origin_evidence(o),
                                                  ("n_speeds_flagged", m["n_speeds_flagged"]), ("n_ok", n_ok))))
    return out


# ---------------------------------------------------------------------------------
# the paper (only for the paper's glider)
# ---------------------------------------------------------------------------------
def _gap_rpm(band: Sequence[float]) -> float:
    """Signed distance of a band from the paper's range: > 0 above, < 0 below, 0 overlapping."""
    lo_p, hi_p = PAPER_BAND_RPM
    if band[0] > hi_p:
        return float(band[0] - hi_p)
    if band[1] < lo_p:
        return float(band[1] - lo_p)
    return 0.0


def _gap_words(gap: float) -> str:
    if gap == 0.0:
        return "overlaps it"
    return f"lies {abs(gap):.0f} rpm {'above' if gap > 0 else 'below'} it"


def _paper_band(origins: Sequence[BandOrigin], confirmation: Finding) -> list[Finding]:
    lo_p, hi_p = PAPER_BAND_RPM
    if not origins:
        return [Finding("paper", f"The paper reports a risk around {lo_p:.0f}-{hi_p:.0f} rpm; this model predicts "
                        "no unstable band there at the paper's damping and asymmetry.", (("bands_rpm", []),))]
    out = []
    ev = dict(confirmation.evidence)
    for o in origins:
        gap = _gap_rpm(o.band_rpm)
        text = (f"The paper reports the risk around {lo_p:.0f}-{hi_p:.0f} rpm; this model's band {_band_text(o)} "
                f"{_gap_words(gap)}, and the multibody model agrees at {ev.get('n_inside_agree', 0)} of "
                f"{ev.get('n_inside', 0)} speeds inside it. The paper gives no geometry, so its band speed "
                "cannot be reproduced here.")
        out.append(Finding("paper", text, (("paper_band_rpm", list(PAPER_BAND_RPM)), ("band_rpm", list(o.band_rpm)),
                                           ("gap_rpm", gap), ("n_inside_agree", ev.get("n_inside_agree", 0)))))
    return out


def _paper_hypotheses(own: Sequence[BandOrigin], mutations: Sequence[Mapping],
                      origins: Mapping[str, Sequence[BandOrigin]], n_ok: int) -> list[Finding]:
    """Mutations whose band lies at the paper's range (PAPER_NEAR_RPM) while the verified band does not."""
    own_gap = min((abs(_gap_rpm(o.band_rpm)) for o in own), default=np.inf)
    out = []
    for m in mutations:
        for o in origins.get(m["name"], ()):
            gap = _gap_rpm(o.band_rpm)
            if abs(gap) > PAPER_NEAR_RPM or own_gap <= PAPER_NEAR_RPM:
                continue
            verified = f"the verified band is {own_gap:.0f} rpm away" if own else "the verified model has no band"
            text = (f"Evidence on the paper's band: with mutation '{m['name']}' this model's band moves to "
                    f"{_band_text(o)}, which {_gap_words(gap)} ({verified}){_coincidence(o)}. "
                    f"The multibody model rejects that model at {m['n_speeds_flagged']} of {n_ok} speeds. "
                    "An error of this kind in the paper's model would explain the different band speed; the "
                    "paper's geometry is unknown, so this is a hypothesis, not a proof.")
            out.append(Finding("paper", text, (("mutation", m["name"]), ("band_rpm", list(o.band_rpm)),
                                               ("gap_rpm", gap), ("verified_gap_rpm", own_gap if own else None),
                                               ("n_speeds_flagged", m["n_speeds_flagged"]))))
    return out


def _paper_multipliers(stab: Mapping, claim: tuple[float, bool], figure: str) -> Finding:
    speed, paper_unstable = claim
    mod = float(stab["max_multiplier_modulus"])
    ours = mod > 1.0
    paper = "one multiplier minimally above 1" if paper_unstable else "all multipliers inside the unit circle"
    text = (f"At {float(stab['speed_rpm']):.0f} rpm the largest Floquet multiplier modulus is {mod:.6f} "
            f"({'outside' if ours else 'inside'} the unit circle; max Re rho = {float(stab['max_real_exponent']):.4f} "
            f"1/s). The paper ({figure}) shows {paper}: "
            f"this model {'agrees' if ours == paper_unstable else 'disagrees'}.")
    return Finding("paper", text, (("speed_rpm", float(stab["speed_rpm"])), ("max_multiplier_modulus", mod),
                                   ("paper_speed_rpm", speed), ("paper_unstable", paper_unstable)))


def _paper_rundown(desc: Description) -> Finding:
    crossings = []
    for order in ORDERS:
        cs = critical_speeds(desc, order, max_speed_rpm=2.0 * PAPER_RUNDOWN_RESONANCE_RPM)
        for whirl, per in (("forward", cs.forward_rpm), ("backward", cs.backward_rpm)):
            crossings += [(abs(x - PAPER_RUNDOWN_RESONANCE_RPM), x, whirl, order, i + 1)
                          for i, xs in enumerate(per) for x in xs]
    _, x, whirl, order, mode = min(crossings)
    text = (f"The paper's measured run-down (Fig. 4) shows resonance effects around "
            f"{PAPER_RUNDOWN_RESONANCE_RPM:.0f} rpm; this model's nearest critical speed is the {whirl} {order}x "
            f"of mode {mode} at {x:.1f} rpm ({x - PAPER_RUNDOWN_RESONANCE_RPM:+.0f} rpm).")
    return Finding("paper", text, (("paper_rundown_rpm", PAPER_RUNDOWN_RESONANCE_RPM), ("crossing_rpm", x),
                                   ("whirl", whirl), ("order", order), ("mode", mode)))


# ---------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------
def build_findings(desc: Description, bands: Sequence[Sequence[float]], stab1125: Mapping, stab2500: Mapping,
                   points: Sequence[Mapping], mutations: Sequence[Mapping], *,
                   origins: Sequence[BandOrigin] | None = None,
                   mutation_band_origins: Mapping[str, Sequence[BandOrigin]] | None = None) -> list[Finding]:
    """The report's findings from computed facts (the inputs of ``validate``'s old ``_findings``).

    Parameters
    ----------
    desc : the validated description.
    bands : its unstable bands, [[lo, hi], ...] rpm (results["unstable_bands_rpm"]).
    stab1125, stab2500 : Floquet payloads at the paper's two speeds (results["multipliers"]["1125"/"2500"]:
        ``speed_rpm``, ``max_multiplier_modulus``, ``max_real_exponent``); used only for the paper's glider.
    points : the sweep's per-speed entries (results["speeds"]: ``status``, ``verdict``, ``speed_rpm``,
        ``leading_delta_re_1_s``).
    mutations : results["mutations"] (``name``, ``band_rpm``, ``n_speeds_flagged``).
    origins : precomputed :func:`~linear_models.band_origin.band_origin` of each band (else computed).
    mutation_band_origins : precomputed :func:`mutation_origins` (else computed).

    Returns
    -------
    list of :class:`Finding`: one per band (its origin), the multibody confirmation, one per
    moved mutation band, and, for the paper's glider only, the comparisons with the paper.
    """
    bands = [tuple(float(x) for x in b) for b in bands]
    own = list(origins) if origins is not None else [band_origin(desc, b) for b in bands]
    mut = (dict(mutation_band_origins) if mutation_band_origins is not None
           else mutation_origins(desc, mutations, bands))
    n_ok = len(_ok(points))
    conf = _confirmation(bands, points, desc)
    out = [_band_finding(o) for o in own] + [conf] + _mutation_findings(mutations, mut, n_ok)
    if is_paper_glider(desc):
        out += _paper_band(own, conf) + _paper_hypotheses(own, mutations, mut, n_ok)
        out += [_paper_multipliers(stab1125, PAPER_FIG7, "Fig. 7"), _paper_multipliers(stab2500, PAPER_FIG8, "Fig. 8"),
                _paper_rundown(desc)]
    return out
