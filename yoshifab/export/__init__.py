"""Exporters: Build -> bytes. One function (:func:`write.write_build`) writes files."""
