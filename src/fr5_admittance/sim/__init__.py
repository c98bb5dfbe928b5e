"""sim sub-package."""
