"""One module per study kind of ``[study]``; each exposes ``run(context, ...) -> its frozen result``
(the earlier results it starts from as arguments; see sharpfmu.master.run)."""
