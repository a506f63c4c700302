//! Errors as one line of text.

/// An error and its causes on one line, each cause once: "storing 12 buildings: db
/// error: ERROR: deadlock detected".
///
/// A cause whose text the message already ends with is not repeated (drivers often
/// wrap an error and print it as their own).
///
/// ```
/// let io = std::io::Error::new(std::io::ErrorKind::Other, "disk full");
/// assert_eq!(tetto::error::chain(&io), "disk full");
/// ```
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let next = c.to_string();
        if !text.ends_with(&next) {
            text.push_str(": ");
            text.push_str(&next);
        }
        cause = c.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::chain;

    #[derive(Debug, thiserror::Error)]
    #[error("{0}")]
    struct Wrap(String, #[source] std::io::Error);

    #[test]
    fn a_chain_names_every_cause_once() {
        let inner = std::io::Error::other("connection reset");
        assert_eq!(
            chain(&Wrap("storing".into(), inner)),
            "storing: connection reset"
        );
        let inner = std::io::Error::other("connection reset");
        assert_eq!(
            chain(&Wrap("storing: connection reset".into(), inner)),
            "storing: connection reset"
        );
    }
}
