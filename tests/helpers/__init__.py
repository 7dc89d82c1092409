"""What several test modules share: helpers, and the host scripts the tests start in processes of their own."""
