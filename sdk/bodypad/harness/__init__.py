"""The measuring harnesses behind ``bodypad eval`` and ``bodypad bench``.

Each runs whatever stages exist and reports the keys it can; each stage
adds its own measurements here.
"""
