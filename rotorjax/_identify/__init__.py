"""Identification of rotor parameters from a measured orbit (`identify`), and the ranking
of contact laws by their fits to one record (`compare_contact_laws`)."""

from ._api import Fit as Fit
from ._api import identify as identify
from ._api import multiple_shooting as multiple_shooting
from ._compare import ContactLawComparison as ContactLawComparison
from ._compare import compare_contact_laws as compare_contact_laws
from ._shooting import MultipleShooting as MultipleShooting
