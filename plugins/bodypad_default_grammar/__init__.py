"""bodypad's bundled grammars, registered exactly like a third-party plugin's.

- ``default``: the paper's table (Y-pose → "yes", bow → "exit").
- ``wave``: a temporal gesture from the skeleton history — a hand held above
  its shoulder and swung side to side fires ``"wave"``.
"""
