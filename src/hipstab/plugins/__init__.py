"""hipstab's built-in plugins. Each subpackage imports core, never another plugin."""
