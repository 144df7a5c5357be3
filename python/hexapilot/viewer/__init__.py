"""``hexapilot view``: the platform and the cues in the browser, live or from a run folder
(docs/viewer.md).

``runfolder`` reads run folders into motions, ``legs`` colours the legs by their use of the
limits, ``charts`` and ``scene`` draw (viser), ``app`` serves the page. Only ``charts``,
``scene`` and ``app`` use viser, and they take its objects as given; ``runfolder`` and ``legs``
import nothing of it.
"""
