"""The stages behind the entry points: each module builds the parser of one ``python -m sb3_avt.<stage>``
(``make_parser``) and runs it (``run``), calling evaluation to measure and reporting to write.

The entry scripts ``sb3_avt/<stage>.py`` only parse and call these; ``jobs`` runs a list of stage
runs one after another or as Ray tasks.
"""
