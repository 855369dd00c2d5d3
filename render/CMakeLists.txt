# understory_render: the renderer (no window, no context). Owned by the renderer work.
