# CPack configuration (filled in below)
