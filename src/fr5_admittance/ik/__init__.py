"""ik sub-package."""
