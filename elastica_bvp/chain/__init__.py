"""The paper's discrete chain (Sec. II A), a second model behind the same scenes."""
