// Compiled once so plex_torch_pch has a translation unit to own the precompiled header.
