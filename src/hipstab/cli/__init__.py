"""Subcommands of ``hipstab`` beyond the foundation's; each module has ``register(subparsers)``."""
