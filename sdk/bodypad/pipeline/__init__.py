"""The per-frame pipeline: frames → silhouettes → voxels → skeleton → pose → commands.

Data flows one way; each module imports only those before it.
"""
