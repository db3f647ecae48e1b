"""The declared questionnaire response models of a virtual study, by name (kept light: the command line's
help lists them without loading the simulator).

``skip`` skips every questionnaire step, naming the model as the reason; ``paper-ordinal`` answers every
item through the tablet's path from an ordinal model calibrated to the paper's subjective results
(``server.virtual.responses``, docs/virtual.md).
"""

RESPONSE_MODELS = ("skip", "paper-ordinal")
"""Every declared name; ``server.virtual.study`` runs each of them."""

DESCRIPTIONS = {
    "skip": "every questionnaire step is skipped",
    "paper-ordinal": "every item is answered (ordinal model calibrated to the paper's subjective means)",
}
