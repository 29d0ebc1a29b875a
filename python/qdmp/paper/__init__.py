"""The paper's application, beside the library: its simulation study as
scenarios (``scenarios``), the report with its claims and verdicts
(``report``), the sensitivity map (``sensitivity``) and their figures
(``figures``), all over qdmp's public API. ``qdmp reproduce`` runs it;
:func:`reproduce` is the same from Python, on the embedded demo or on a
user's own recording."""

from .scenarios import (DEFAULT_SCENARIOS, PAPER, SCENARIOS, USER_DEMO_LEAVES_OUT, Context, Outcome, Reproduction,
                        reproduce, run_scenario, uniform_demo)

__all__ = ["reproduce", "Reproduction", "Context", "Outcome", "SCENARIOS", "DEFAULT_SCENARIOS", "USER_DEMO_LEAVES_OUT",
           "PAPER", "run_scenario", "uniform_demo"]
