"""Case files and what they name: the case model, its resolution through the registry, parameters, materials, units."""
