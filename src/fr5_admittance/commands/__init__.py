"""Sub-commands of ``fr5-admittance``; each module defines ``register(subparsers)``."""
