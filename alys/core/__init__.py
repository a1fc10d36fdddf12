"""The bottom layer of alys: what every other layer builds on, importing none of them.

model       the model description of eqs. (1)-(3), with exact (SymPy-friendly) parameters
result      the result contract (``Result``, ``provenance()``, ``to_dataframe()``)
errors      ``InputError``, ``MissingExtra``, ``SolverError``
io          atomic writes and validated reads
progress    the one meaning of ``progress=`` (True, False/None, or a callable (done, total)) and the bar
pool        the one pool convention (``pool=``: None, an executor, ``.map`` or a map-like callable)
store       the one store interface (SQLite, validated on read, stale claims taken over)
"""
