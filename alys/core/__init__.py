"""The bottom layer of alys: what every other layer builds on, importing none of them.

model       the model description of eqs. (1)-(3), with exact (SymPy-friendly) parameters
result      the result contract (``Result``, ``provenance()``, ``to_dataframe()``)
errors      ``InputError``, ``MissingExtra``, ``SolverError``
io          atomic writes and validated reads
progress    progress bars and the one pool convention
"""
